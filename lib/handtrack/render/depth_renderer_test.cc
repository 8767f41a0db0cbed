#include "handtrack/render/depth_renderer.h"

#include <gtest/gtest.h>

#include <string>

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

}  // namespace
}  // namespace handtrack
