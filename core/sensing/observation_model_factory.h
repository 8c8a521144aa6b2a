#pragma once

// The one place that chooses the camera model a scene asks for (planner.observation_model): the
// ray-cast model (in pto::core) or the rendered one (target pto_core_render, behind
// makeRenderedObservationModel, so that nothing else in core sees GL).

#include <memory>

#include "pto/core/sensing/observation_model.h"
#include "pto/core/world/hypothesis_space.h"
#include "pto/core/world/scene.h"

namespace pto::core {

/// The model the scene asks for. Throws InvalidInputError (field planner.observation_model) when
/// it is the rendered model and this build has no OSMesa.
[[nodiscard]] std::unique_ptr<ObservationModel> makeObservationModel(const Scene& scene,
                                                                     const HypothesisSpace& hypotheses);

}  // namespace pto::core
