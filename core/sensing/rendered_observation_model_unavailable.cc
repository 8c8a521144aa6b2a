// makeRenderedObservationModel in a build without OSMesa (PTO_WITH_OSMESA=OFF).

#include "pto/core/base/errors.h"
#include "pto/core/sensing/rendered_observation_model_factory.h"

namespace pto::core {

std::unique_ptr<ObservationModel> makeRenderedObservationModel(const Scene& /*scene*/,
                                                               const HypothesisSpace& /*hypotheses*/) {
  throw InvalidInputError("planner.observation_model",
                          "the rendered camera model is not available in this build");
}

}  // namespace pto::core
