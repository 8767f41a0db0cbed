#include "handtrack/render/gl/egl_context.h"

#define EGL_NO_X11
#include <EGL/egl.h>
#include <EGL/eglext.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <algorithm>
#include <map>
#include <mutex>
#include <string_view>
#include <vector>

#include "handtrack/util/error.h"

namespace handtrack {
namespace {

// Process-wide malloc tuning for llvmpipe (see the header).
void TuneMallocForSoftwareGl() {
#if defined(__GLIBC__)
  static std::once_flag once;
  std::call_once(once, [] {
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
    // 32 MiB is glibc's largest accepted mmap threshold on 64-bit systems.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
  });
#endif
}

std::string EglErrorName(EGLint error) {
  switch (error) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE:
      return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP:
      return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW:
      return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE:
      return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST:
      return "EGL_CONTEXT_LOST";
    case EGL_BAD_DEVICE_EXT:
      return "EGL_BAD_DEVICE_EXT";
    default:
      return StrCat("EGL error 0x", std::hex, error);
  }
}

std::string LastEglError() { return EglErrorName(eglGetError()); }

bool HasExtension(const char* extensions, std::string_view name) {
  if (extensions == nullptr) return false;
  std::string_view list(extensions);
  size_t pos = 0;
  while ((pos = list.find(name, pos)) != std::string_view::npos) {
    const size_t end = pos + name.size();
    const bool starts = pos == 0 || list[pos - 1] == ' ';
    const bool ends = end == list.size() || list[end] == ' ';
    if (starts && ends) return true;
    pos = end;
  }
  return false;
}

// EGL displays are per-process singletons (one per platform and native
// display), and eglTerminate ends them for every user. This registry
// counts the EglContexts on each display and terminates a display when its
// last one goes, unless the display was initialized before we first used
// it (then it belongs to someone else and is left alone).
class DisplayRegistry {
 public:
  static DisplayRegistry& Get() {
    static DisplayRegistry* registry = new DisplayRegistry;
    return *registry;
  }

  // Initializes `display` if needed and takes a reference. Returns false
  // (with eglGetError() set) if eglInitialize fails.
  bool Acquire(EGLDisplay display) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(display);
    if (it != entries_.end() && it->second.count > 0) {
      ++it->second.count;
      return true;
    }
    // Querying an uninitialized display fails with EGL_NOT_INITIALIZED.
    const bool owned_elsewhere = eglQueryString(display, EGL_VENDOR) != nullptr;
    eglGetError();
    EGLint major = 0, minor = 0;
    if (eglInitialize(display, &major, &minor) != EGL_TRUE) return false;
    entries_[display] = {1, owned_elsewhere};
    return true;
  }

  void Release(EGLDisplay display) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(display);
    if (it == entries_.end() || it->second.count == 0) return;
    if (--it->second.count == 0) {
      if (!it->second.owned_elsewhere) eglTerminate(display);
      entries_.erase(it);
    }
  }

 private:
  struct Entry {
    int count = 0;
    bool owned_elsewhere = false;
  };
  std::mutex mutex_;
  std::map<EGLDisplay, Entry> entries_;
};

struct ExtensionFunctions {
  PFNEGLQUERYDEVICESEXTPROC query_devices = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC query_device_string = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display = nullptr;

  static ExtensionFunctions Load() {
    ExtensionFunctions f;
    f.query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(
        eglGetProcAddress("eglQueryDevicesEXT"));
    f.query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
        eglGetProcAddress("eglQueryDeviceStringEXT"));
    f.get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    return f;
  }
};

// Creates an OpenGL 4.5 core context on an initialized display and checks
// that it binds without a surface. Returns EGL_NO_CONTEXT and appends the
// reason to *why on failure.
EGLContext CreateCoreContext(EGLDisplay display, std::string* why) {
  const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
  if (!HasExtension(extensions, "EGL_KHR_surfaceless_context")) {
    *why += "no EGL_KHR_surfaceless_context";
    return EGL_NO_CONTEXT;
  }
  if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) {
    *why += "eglBindAPI(EGL_OPENGL_API) failed: " + LastEglError();
    return EGL_NO_CONTEXT;
  }
  EGLConfig config = EGL_NO_CONFIG_KHR;
  if (!HasExtension(extensions, "EGL_KHR_no_config_context")) {
    const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,
                                     EGL_SURFACE_TYPE, EGL_PBUFFER_BIT,
                                     EGL_NONE};
    EGLint num_configs = 0;
    if (eglChooseConfig(display, config_attribs, &config, 1, &num_configs) !=
            EGL_TRUE ||
        num_configs < 1) {
      *why += "no EGL config with EGL_OPENGL_BIT: " + LastEglError();
      return EGL_NO_CONTEXT;
    }
  }
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                    4,
                                    EGL_CONTEXT_MINOR_VERSION,
                                    5,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                    EGL_NONE};
  EGLContext context =
      eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
  if (context == EGL_NO_CONTEXT) {
    *why += "eglCreateContext(OpenGL 4.5 core) failed: " + LastEglError();
  }
  return context;
}

// Restores the calling thread's bound EGL client API on scope exit.
class ScopedApi {
 public:
  ScopedApi() : api_(eglQueryAPI()) {}
  ~ScopedApi() {
    if (eglQueryAPI() != api_) eglBindAPI(api_);
  }
  ScopedApi(const ScopedApi&) = delete;
  ScopedApi& operator=(const ScopedApi&) = delete;

 private:
  EGLenum api_;
};

}  // namespace

std::unique_ptr<EglContext> EglContext::Create() {
  TuneMallocForSoftwareGl();
  const ScopedApi restore_api;
  const char* client_extensions =
      eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  eglGetError();  // EGL 1.4 without EGL_EXT_client_extensions sets an error.
  const ExtensionFunctions egl = ExtensionFunctions::Load();
  std::vector<std::string> attempts;

  auto try_display = [&](EGLDisplay display, const std::string& platform,
                         const std::string& device,
                         bool software) -> std::unique_ptr<EglContext> {
    if (display == EGL_NO_DISPLAY) {
      attempts.push_back(
          StrCat(platform, " ", device,
                 ": eglGetPlatformDisplayEXT failed: ", LastEglError()));
      return nullptr;
    }
    if (!DisplayRegistry::Get().Acquire(display)) {
      attempts.push_back(StrCat(platform, " ", device,
                                ": eglInitialize failed: ", LastEglError()));
      return nullptr;
    }
    std::string why;
    EGLContext context = CreateCoreContext(display, &why);
    if (context == EGL_NO_CONTEXT) {
      DisplayRegistry::Get().Release(display);
      attempts.push_back(StrCat(platform, " ", device, ": ", why));
      return nullptr;
    }
    std::unique_ptr<EglContext> result(new EglContext);
    result->display_ = display;
    result->context_ = context;
    result->platform_ = platform;
    result->device_ = device;
    result->software_device_ = software;
    return result;
  };

  const bool have_platform_base =
      HasExtension(client_extensions, "EGL_EXT_platform_base") &&
      egl.get_platform_display != nullptr;
  if (!have_platform_base) {
    HT_THROW("EGL: no EGL_EXT_platform_base (client extensions: ",
             client_extensions ? client_extensions : "none", ")");
  }

  // 1. EGL_EXT_platform_device.
  if (HasExtension(client_extensions, "EGL_EXT_platform_device") &&
      egl.query_devices != nullptr && egl.query_device_string != nullptr) {
    EGLint num_devices = 0;
    if (egl.query_devices(0, nullptr, &num_devices) != EGL_TRUE) {
      attempts.push_back("device: eglQueryDevicesEXT failed: " +
                         LastEglError());
      num_devices = 0;
    }
    std::vector<EGLDeviceEXT> devices(std::max(num_devices, 0));
    if (num_devices > 0 && egl.query_devices(num_devices, devices.data(),
                                             &num_devices) != EGL_TRUE) {
      attempts.push_back("device: eglQueryDevicesEXT failed: " +
                         LastEglError());
      num_devices = 0;
    }
    if (num_devices == 0) attempts.push_back("device: no EGL devices");
    for (int i = 0; i < num_devices; ++i) {
      const char* extensions =
          egl.query_device_string(devices[i], EGL_EXTENSIONS);
      std::string device =
          StrCat("#", i, " [", extensions ? extensions : "", "]");
      if (HasExtension(extensions, "EGL_EXT_device_drm")) {
        const char* file =
            egl.query_device_string(devices[i], EGL_DRM_DEVICE_FILE_EXT);
        if (file != nullptr) device += StrCat(" ", file);
      }
      eglGetError();
      EGLDisplay display = egl.get_platform_display(EGL_PLATFORM_DEVICE_EXT,
                                                    devices[i], nullptr);
      if (auto result = try_display(
              display, "device", device,
              HasExtension(extensions, "EGL_MESA_device_software"))) {
        return result;
      }
    }
  } else {
    attempts.push_back("device: no EGL_EXT_platform_device");
  }

  // 2. EGL_MESA_platform_surfaceless.
  if (HasExtension(client_extensions, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay display = egl.get_platform_display(EGL_PLATFORM_SURFACELESS_MESA,
                                                  EGL_DEFAULT_DISPLAY, nullptr);
    if (auto result = try_display(display, "surfaceless", "default", false)) {
      const char* vendor = eglQueryString(display, EGL_VENDOR);
      result->device_ =
          StrCat("default display, EGL vendor ", vendor ? vendor : "unknown");
      return result;
    }
  } else {
    attempts.push_back("surfaceless: no EGL_MESA_platform_surfaceless");
  }

  std::string message = "EGL: no OpenGL 4.5 core context could be created";
  for (const std::string& attempt : attempts) message += "; " + attempt;
  HT_THROW(message);
}

EglContext::~EglContext() {
  EGLDisplay display = static_cast<EGLDisplay>(display_);
  EGLContext context = static_cast<EGLContext>(context_);
  if (eglGetCurrentContext() == context) {
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
  eglDestroyContext(display, context);
  DisplayRegistry::Get().Release(display);
}

EglContext::ScopedCurrent::ScopedCurrent(const EglContext& context)
    : context_(context) {
  previous_api_ = eglQueryAPI();
  if (previous_api_ != EGL_OPENGL_API) eglBindAPI(EGL_OPENGL_API);
  EGLContext current = eglGetCurrentContext();
  if (current == static_cast<EGLContext>(context.context_)) return;
  previous_display_ = eglGetCurrentDisplay();
  previous_draw_ = eglGetCurrentSurface(EGL_DRAW);
  previous_read_ = eglGetCurrentSurface(EGL_READ);
  previous_context_ = current;
  if (eglMakeCurrent(static_cast<EGLDisplay>(context.display_), EGL_NO_SURFACE,
                     EGL_NO_SURFACE,
                     static_cast<EGLContext>(context.context_)) != EGL_TRUE) {
    const std::string error = LastEglError();
    if (previous_api_ != EGL_OPENGL_API) eglBindAPI(previous_api_);
    HT_THROW("EGL: eglMakeCurrent failed (", error,
             "); is the renderer in use on another thread?");
  }
  switched_ = true;
}

EglContext::ScopedCurrent::~ScopedCurrent() {
  if (switched_) {
    if (previous_context_ != EGL_NO_CONTEXT) {
      eglMakeCurrent(static_cast<EGLDisplay>(previous_display_),
                     static_cast<EGLSurface>(previous_draw_),
                     static_cast<EGLSurface>(previous_read_),
                     static_cast<EGLContext>(previous_context_));
    } else {
      eglMakeCurrent(static_cast<EGLDisplay>(context_.display_), EGL_NO_SURFACE,
                     EGL_NO_SURFACE, EGL_NO_CONTEXT);
    }
  }
  if (previous_api_ != EGL_OPENGL_API) eglBindAPI(previous_api_);
}

}  // namespace handtrack
