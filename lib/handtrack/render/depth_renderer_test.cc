#include "handtrack/render/depth_renderer.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {

TEST(RenderBackend, NamesRoundTrip) {
  for (const RenderBackend backend :
       {RenderBackend::kAuto, RenderBackend::kCpu, RenderBackend::kEgl}) {
    EXPECT_EQ(ParseRenderBackend(RenderBackendName(backend)), backend);
  }
  EXPECT_EQ(RenderBackendName(RenderBackend::kAuto), "auto");
  EXPECT_EQ(RenderBackendName(RenderBackend::kCpu), "cpu");
  EXPECT_EQ(RenderBackendName(RenderBackend::kEgl), "egl");
  EXPECT_EQ(RendererOptions().backend, RenderBackend::kAuto);
}

TEST(RenderBackend, UnknownNameThrowsNamingItAndTheAcceptedOnes) {
  try {
    ParseRenderBackend("vulkan");
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "unknown render backend 'vulkan' (expected auto, cpu or egl)");
  }
  EXPECT_THROW(ParseRenderBackend("CPU"), Error);
  EXPECT_THROW(ParseRenderBackend(""), Error);
}

TEST(RenderBackend, CpuIsAlwaysAvailable) {
  RendererOptions options;
  options.backend = RenderBackend::kCpu;
  EXPECT_EQ(CreateDepthRenderer(options)->Name(), "cpu");
  EXPECT_EQ(AvailableRenderBackends().front(), "cpu");
}

#ifdef HANDTRACK_WITH_EGL
TEST(RenderBackend, EglIsCompiledIn) {
  EXPECT_EQ(AvailableRenderBackends(),
            (std::vector<std::string>{"cpu", "egl"}));
}
#else
// Configured with -DHANDTRACK_WITH_EGL=OFF: only the CPU backend exists.
TEST(RenderBackend, WithoutEglAutoIsCpuAndEglThrows) {
  EXPECT_EQ(AvailableRenderBackends(), std::vector<std::string>{"cpu"});
  RendererOptions options;
  EXPECT_EQ(CreateDepthRenderer(options)->Name(), "cpu");
  options.backend = RenderBackend::kEgl;
  try {
    CreateDepthRenderer(options);
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("this build has no EGL backend"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("-DHANDTRACK_WITH_EGL=ON"),
              std::string::npos)
        << e.what();
  }
}
#endif

}  // namespace
}  // namespace handtrack
