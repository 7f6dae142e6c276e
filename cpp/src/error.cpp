#include "dlomimic/error.hpp"

namespace dlomimic {

const char* to_string(Status status) {
  switch (status) {
    case Status::Ok: return "ok";
    case Status::InvalidInput: return "invalid_input";
    case Status::Finished: return "finished";
  }
  return "unknown";
}

}  // namespace dlomimic
