#pragma once
// The OpenGL platform this process renders with. MuJoCo 2.2 resolves its GL entry points once per
// process through the first platform library it finds (OSMesa, GLX, EGL), so one process uses one
// platform: offscreen Renderers (OSMesa) or Viewer windows (GLFW/GLX), not both.
namespace dlomimic::sim {

enum class GlPlatform {
  None = 0,
  OSMesa,  //!< offscreen software rendering (Renderer)
  Glfw,    //!< a window through GLFW (Viewer)
};

//! Records that `platform` is used by this process; throws dlomimic::Error naming both platforms if
//! another one was claimed before. Idempotent for the same platform.
void claim_gl_platform(GlPlatform platform);

//! The platform claimed so far (None before the first Renderer or Viewer).
GlPlatform gl_platform();

//! "osmesa", "glfw" or "none".
const char* to_string(GlPlatform platform);

}  // namespace dlomimic::sim
