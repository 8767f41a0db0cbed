handtrack_add_library(NAME render
  SOURCES depth_renderer.cc golden_energy.cc cpu/cpu_renderer.cc
          gl/egl_context.cc gl/gl_renderer.cc
  PUBLIC_LIBS handtrack_hand handtrack_image handtrack_util
  PRIVATE_LIBS OpenGL::EGL OpenGL::OpenGL)
handtrack_add_test(NAME render/depth_renderer SOURCES depth_renderer_test.cc LIBS handtrack_render)
handtrack_add_test(NAME render/cpu_renderer SOURCES cpu/cpu_renderer_test.cc LIBS handtrack_render handtrack_mesh)
handtrack_add_test(NAME render/golden_energy SOURCES golden_energy_test.cc LIBS handtrack_render handtrack_mesh)
handtrack_add_test(NAME render/backend_agreement SOURCES backend_agreement_test.cc LIBS handtrack_render handtrack_mesh)
