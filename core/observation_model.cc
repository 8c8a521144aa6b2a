#include "pto/core/observation_model.h"

#include "pto/core/errors.h"
#include "pto/core/geometric_observation_model.h"
#ifdef PTO_WITH_OSMESA
#include "pto/core/rendered_observation_model.h"
#endif

namespace pto::core {

std::unique_ptr<ObservationModel> makeObservationModel(const Scene& scene,
                                                       const HypothesisSpace& hypotheses) {
  if (scene.planner.observation_model == ObservationModelKind::kRendered) {
#ifdef PTO_WITH_OSMESA
    return std::make_unique<RenderedObservationModel>(scene, hypotheses);
#else
    throw InvalidInputError("planner.observation_model",
                            "the rendered camera model is not available in this build");
#endif
  }
  return std::make_unique<GeometricObservationModel>(scene, hypotheses);
}

}  // namespace pto::core
