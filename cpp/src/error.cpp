#include "dlomimic/error.hpp"

namespace dlomimic {

const char* to_string(Status status) {
  switch (status) {
    case Status::Ok: return "ok";
    case Status::InvalidInput: return "invalid_input";
    case Status::Finished: return "finished";
    case Status::SafetyStop: return "safety_stop";
    case Status::PhysicsError: return "physics_error";
  }
  return "unknown";
}

}  // namespace dlomimic
