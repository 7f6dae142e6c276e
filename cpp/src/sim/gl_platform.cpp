#include "dlomimic/sim/gl_platform.hpp"

#include <mutex>
#include <string>

#include "dlomimic/error.hpp"

namespace dlomimic::sim {
namespace {
std::mutex platform_mutex;
GlPlatform claimed = GlPlatform::None;
}  // namespace

const char* to_string(GlPlatform platform) {
  switch (platform) {
    case GlPlatform::None: return "none";
    case GlPlatform::OSMesa: return "osmesa";
    case GlPlatform::Glfw: return "glfw";
  }
  return "unknown";
}

void claim_gl_platform(GlPlatform platform) {
  std::lock_guard<std::mutex> lock(platform_mutex);
  if (claimed == GlPlatform::None || claimed == platform) {
    claimed = platform;
    return;
  }
  throw Error(std::string("this process already renders with OpenGL platform '") +
              to_string(claimed) + "' and cannot also use '" + to_string(platform) +
              "' (MuJoCo 2.2 loads its GL functions once per process): use offscreen Renderers "
              "and a Viewer window in separate processes");
}

GlPlatform gl_platform() {
  std::lock_guard<std::mutex> lock(platform_mutex);
  return claimed;
}

}  // namespace dlomimic::sim
