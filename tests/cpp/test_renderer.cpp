// Offscreen RGB-D rendering against analytic geometry: a tilted camera over a floor plane and a box;
// every pixel's depth is compared with the ray-plane intersection computed here independently.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>

#include "dlomimic/error.hpp"
#include "dlomimic/sim/renderer.hpp"

namespace {

using dlomimic::sim::Renderer;
using dlomimic::sim::RgbdFrame;

// Camera 1.2 m above the floor, pitched 25 deg about its x axis (y axis tilted towards +y).
const char* kModel = R"(<mujoco>
  <visual><global offwidth="320" offheight="240"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="3 3 0.1" rgba="0.8 0.8 0.8 1"/>
    <geom name="box" type="box" pos="0.25 0.6 0.1" size="0.1 0.1 0.1" rgba="1 0 0 1"/>
    <camera name="tilted" pos="0.1 0.2 1.2" xyaxes="1 0 0 0 0.906307787 0.422618262" fovy="50"/>
    <camera name="other" pos="0 0 2" xyaxes="1 0 0 0 1 0"/>
  </worldbody>
</mujoco>)";

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

class RendererTest : public ::testing::Test {
 protected:
  void SetUp() override {
    mjVFS vfs;
    mj_defaultVFS(&vfs);
    const size_t size = std::strlen(kModel);
    ASSERT_EQ(mj_makeEmptyFileVFS(&vfs, "model.xml", static_cast<int>(size)), 0);
    std::memcpy(vfs.filedata[mj_findFileVFS(&vfs, "model.xml")], kModel, size);
    char error[1000] = "";
    model.reset(mj_loadXML("model.xml", &vfs, error, sizeof(error)));
    mj_deleteVFS(&vfs);
    ASSERT_TRUE(model) << error;
    data.reset(mj_makeData(model.get()));
    mj_forward(model.get(), data.get());
  }
  std::unique_ptr<mjModel, ModelDeleter> model;
  std::unique_ptr<mjData, DataDeleter> data;
};

TEST_F(RendererTest, DepthMatchesRayPlaneIntersections) {
  Renderer renderer(model.get(), 320, 240);
  const RgbdFrame frame = renderer.render(data.get(), "tilted");
  ASSERT_EQ(frame.rgb.size(), 320u * 240u * 3u);
  ASSERT_EQ(frame.depth.size(), 320u * 240u);
  // Independent camera model: fy from fovy, principal point at the image centre.
  const double f = 0.5 * 240 / std::tan(0.5 * 50.0 * M_PI / 180.0);
  EXPECT_NEAR(frame.intrinsics.fy, f, 1e-9);
  EXPECT_NEAR(frame.intrinsics.fx, f, 1e-9);
  EXPECT_DOUBLE_EQ(frame.intrinsics.cx, 159.5);
  EXPECT_DOUBLE_EQ(frame.intrinsics.cy, 119.5);
  const Eigen::Vector3d c(0.1, 0.2, 1.2);
  const Eigen::Vector3d x(1, 0, 0), y(0, 0.906307787, 0.422618262);
  Eigen::Matrix3d R;
  R << x, y, x.cross(y);
  EXPECT_TRUE(frame.camera_position.isApprox(c, 1e-9));
  EXPECT_TRUE(frame.camera_rotation.isApprox(R, 1e-6));

  int floor_pixels = 0, box_top_pixels = 0;
  for (int v = 0; v < 240; v += 3) {
    for (int u = 0; u < 320; u += 3) {
      const Eigen::Vector3d ray = R * Eigen::Vector3d((u - 159.5) / f, -(v - 119.5) / f, -1.0);
      const double depth = frame.depth[v * 320 + u];
      const Eigen::Vector3d p = frame.camera_position + depth * ray;
      // Floor pixels: the back-projected point is on z = 0 and the depth is the intersection's.
      const double floor_depth = -c.z() / ray.z();
      const Eigen::Vector3d on_floor = c + floor_depth * ray;
      // (the box hides the floor up to its shadow cast from the camera: a generous region)
      const bool under_box = on_floor.x() > 0.1 && on_floor.x() < 0.6 && on_floor.y() > 0.4;
      if (!under_box && std::abs(on_floor.x()) < 2.5 && std::abs(on_floor.y()) < 2.5) {
        EXPECT_NEAR(depth, floor_depth, 2e-3) << "pixel " << u << "," << v;
        EXPECT_NEAR(p.z(), 0.0, 2e-3) << "pixel " << u << "," << v;
        ++floor_pixels;
      }
      // Box top (z = 0.2) pixels well inside its square.
      const double top_depth = (0.2 - c.z()) / ray.z();
      const Eigen::Vector3d on_top = c + top_depth * ray;
      if (std::abs(on_top.x() - 0.25) < 0.09 && std::abs(on_top.y() - 0.6) < 0.09) {
        EXPECT_NEAR(depth, top_depth, 2e-3) << "pixel " << u << "," << v;
        const std::uint8_t* rgb = &frame.rgb[3 * (v * 320 + u)];
        EXPECT_GT(rgb[0], 100);
        EXPECT_LT(rgb[1], 60);
        ++box_top_pixels;
      }
    }
  }
  EXPECT_GT(floor_pixels, 3000);
  EXPECT_GT(box_top_pixels, 20);
  // backproject() agrees with the ray model above.
  const double d = frame.depth[100 * 320 + 200];
  const Eigen::Vector3d expected =
      c + d * (R * Eigen::Vector3d((200 - 159.5) / f, -(100 - 119.5) / f, -1.0));
  EXPECT_TRUE(dlomimic::sim::backproject(frame, 200, 100, d).isApprox(expected, 1e-9));
}

TEST_F(RendererTest, UnknownCameraListsTheValidOnes) {
  Renderer renderer(model.get(), 320, 240);
  try {
    renderer.render(data.get(), "head");
    FAIL() << "expected ParameterError";
  } catch (const dlomimic::ParameterError& e) {
    EXPECT_STREQ(e.what(), "unknown camera 'head'; valid cameras: 'tilted', 'other'");
  }
}

TEST_F(RendererTest, SizeBeyondTheOffscreenBufferIsRejected) {
  EXPECT_THROW(Renderer(model.get(), 640, 480), dlomimic::ParameterError);
  EXPECT_THROW(Renderer(model.get(), 0, 240), dlomimic::ParameterError);
}

TEST_F(RendererTest, SeveralContextsRenderTheSameImage) {
  RgbdFrame first;
  {
    Renderer renderer(model.get(), 320, 240);
    first = renderer.render(data.get(), "tilted");
  }
  Renderer a(model.get(), 320, 240);
  Renderer b(model.get(), 320, 240);
  const RgbdFrame from_b = b.render(data.get(), "tilted");
  const RgbdFrame from_a = a.render(data.get(), "tilted");
  EXPECT_EQ(from_a.rgb, first.rgb);
  EXPECT_EQ(from_b.rgb, first.rgb);
  EXPECT_EQ(from_a.depth, first.depth);
}

TEST_F(RendererTest, DepthNoiseIsSeededGaussian) {
  Renderer renderer(model.get(), 320, 240);
  const RgbdFrame clean = renderer.render(data.get(), "other");
  RgbdFrame noisy = clean, again = clean;
  dlomimic::sim::add_depth_noise(noisy, 0.003, 7);
  dlomimic::sim::add_depth_noise(again, 0.003, 7);
  EXPECT_EQ(noisy.depth, again.depth);
  double sum = 0.0, sum2 = 0.0;
  for (size_t i = 0; i < clean.depth.size(); ++i) {
    const double e = noisy.depth[i] - clean.depth[i];
    sum += e;
    sum2 += e * e;
  }
  const double n = static_cast<double>(clean.depth.size());
  EXPECT_NEAR(sum / n, 0.0, 1e-4);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.003, 1e-4);
  EXPECT_THROW(dlomimic::sim::add_depth_noise(noisy, -1.0, 7), dlomimic::ParameterError);
}

}  // namespace
