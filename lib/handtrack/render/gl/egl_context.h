#pragma once

#include <memory>
#include <string>

namespace handtrack {

// The platform half of the EGL backend: a headless EGL display with an
// OpenGL 4.5 core-profile context and no surface (callers render into
// framebuffer objects). Create() tries, in order:
//   1. EGL_EXT_platform_device: every device eglQueryDevicesEXT lists, in
//      order, keeping the first that yields a 4.5 core context (how NVIDIA
//      and Mesa expose GPUs without a window system);
//   2. EGL_MESA_platform_surfaceless on the default display.
// Extension entry points are loaded with eglGetProcAddress.
//
// Threading: an EglContext is not thread-safe. Bind it with ScopedCurrent
// on the thread that issues GL calls; the binding is undone when the scope
// ends, so the context is never left current on a thread between calls and
// successive calls may come from different threads (one at a time).
//
// Before the first context is created, Create() raises glibc's malloc trim
// and mmap thresholds (mallopt M_TRIM_THRESHOLD / M_MMAP_THRESHOLD) for the
// whole process: with the defaults, llvmpipe's per-flush allocations are
// returned to the kernel and page-fault again on every flush.
class EglContext {
 public:
  // Throws handtrack::Error naming what every attempt reported when no
  // OpenGL 4.5 core context can be created.
  static std::unique_ptr<EglContext> Create();
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  // "device" or "surfaceless".
  const std::string& platform() const { return platform_; }
  // The EGL device's extensions and DRM node (device platform), or the
  // display's vendor string (surfaceless).
  const std::string& device_description() const { return device_; }
  // True when the EGL device advertises EGL_MESA_device_software.
  bool software_device() const { return software_device_; }

  // Makes the context current (with no surface, OpenGL API bound) on the
  // calling thread for the lifetime of the scope, then restores whatever
  // EGL context, surfaces and client API were current before. Throws if
  // the context cannot be bound (e.g. it is current on another thread).
  class ScopedCurrent {
   public:
    explicit ScopedCurrent(const EglContext& context);
    ~ScopedCurrent();
    ScopedCurrent(const ScopedCurrent&) = delete;
    ScopedCurrent& operator=(const ScopedCurrent&) = delete;

   private:
    const EglContext& context_;
    bool switched_ = false;
    unsigned int previous_api_ = 0;
    void* previous_display_ = nullptr;
    void* previous_draw_ = nullptr;
    void* previous_read_ = nullptr;
    void* previous_context_ = nullptr;
  };

 private:
  EglContext() = default;

  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  std::string platform_;
  std::string device_;
  bool software_device_ = false;
};

}  // namespace handtrack
