#pragma once

#include <ompl/base/StateSpace.h>

#include "pto/core/robot/configuration_space.h"

namespace pto::core {

/// One state of the last space it was asked for, kept between calls and freed with its owner:
/// the collision checkers step motions of whatever space they are given through it (a state
/// allocated per motion would cost more than a short check).
class ScratchState {
 public:
  ScratchState() = default;
  ~ScratchState() {
    if (state_ != nullptr) space_->freeState(state_);
  }
  ScratchState(const ScratchState&) = delete;
  ScratchState& operator=(const ScratchState&) = delete;

  /// A state of `space`: the same one while the space stays the same.
  ConfigurationSpace::State* of(const ConfigurationSpace& space) {
    if (space_ != space.space()) {
      if (state_ != nullptr) space_->freeState(state_);
      space_ = space.space();
      state_ = space_->allocState();
    }
    return state_;
  }

 private:
  ompl::base::StateSpacePtr space_;
  ConfigurationSpace::State* state_ = nullptr;
};

}  // namespace pto::core
