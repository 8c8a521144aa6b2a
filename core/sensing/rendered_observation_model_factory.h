#pragma once

// The rendered camera behind a factory (as Drake's MakeRenderEngineGl): target pto_core_render
// defines it, with OSMesa (rendered_observation_model_factory.cc) or, in a build without it
// (PTO_WITH_OSMESA=OFF), as an error (rendered_observation_model_unavailable.cc). Callers include
// no GL header and need no build flag.

#include <memory>

#include "pto/core/sensing/observation_model.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// A RenderedObservationModel for the scene. Throws InvalidInputError with the field
/// planner.observation_model when the build has no OSMesa.
[[nodiscard]] std::unique_ptr<ObservationModel> makeRenderedObservationModel(
    const Scene& scene, const HypothesisSpace& hypotheses);

}  // namespace pto::core
