#include "pto/core/sensing/observation_model_factory.h"

#include "pto/core/sensing/ray_cast_observation_model.h"
#include "pto/core/sensing/rendered_observation_model_factory.h"

namespace pto::core {

std::unique_ptr<ObservationModel> makeObservationModel(const Scene& scene,
                                                       const HypothesisSpace& hypotheses) {
  if (scene.planner.observation_model == ObservationModelKind::kRendered) {
    return makeRenderedObservationModel(scene, hypotheses);
  }
  return std::make_unique<RayCastObservationModel>(scene, hypotheses);
}

}  // namespace pto::core
