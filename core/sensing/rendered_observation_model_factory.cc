#include "pto/core/sensing/rendered_observation_model_factory.h"

#include "pto/core/sensing/rendered_observation_model.h"

namespace pto::core {

std::unique_ptr<ObservationModel> makeRenderedObservationModel(const Scene& scene,
                                                               const HypothesisSpace& hypotheses) {
  return std::make_unique<RenderedObservationModel>(scene, hypotheses);
}

}  // namespace pto::core
