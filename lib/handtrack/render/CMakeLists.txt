# The CPU backend is always built; the EGL one only with HANDTRACK_WITH_EGL.
set(render_sources depth_renderer.cc golden_energy.cc cpu/cpu_renderer.cc)
set(render_private_libs)
if(HANDTRACK_WITH_EGL)
  list(APPEND render_sources gl/egl_context.cc gl/gl_renderer.cc)
  list(APPEND render_private_libs OpenGL::EGL OpenGL::OpenGL)
endif()
handtrack_add_library(NAME render
  SOURCES ${render_sources}
  PUBLIC_LIBS handtrack_hand handtrack_image handtrack_util
  PRIVATE_LIBS ${render_private_libs})
# The CPU kernels' instruction-set paths must give the same bits (see
# cpu_renderer.cc): no fused multiply-adds, even where a global -march
# would allow them.
set_source_files_properties(cpu/cpu_renderer.cc PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off")
handtrack_add_test(NAME render/depth_renderer SOURCES depth_renderer_test.cc LIBS handtrack_render)
handtrack_add_test(NAME render/cpu_renderer SOURCES cpu/cpu_renderer_test.cc LIBS handtrack_render handtrack_mesh)
handtrack_add_test(NAME render/golden_energy SOURCES golden_energy_test.cc LIBS handtrack_render handtrack_mesh)
if(HANDTRACK_WITH_EGL)
  target_compile_definitions(handtrack_render PRIVATE HANDTRACK_WITH_EGL)
  if(HANDTRACK_BUILD_TESTS)
    # depth_renderer_test checks what "egl" does in a build with and without it.
    target_compile_definitions(test_render_depth_renderer PRIVATE HANDTRACK_WITH_EGL)
  endif()
  # Compares the EGL backend with the CPU one: only a build with EGL has it.
  handtrack_add_test(NAME render/backend_agreement SOURCES backend_agreement_test.cc LIBS handtrack_render handtrack_mesh)
  if(HANDTRACK_SANITIZE)
    # Mesa leaks 112 bytes of per-thread state in a driver module it has
    # unloaded by exit, so the stack has no module name that
    # scripts/lsan.supp could match (docs/reliability.md): leak checking is
    # off for this test alone; ASan and UBSan stay on.
    set_tests_properties(render/backend_agreement PROPERTIES ENVIRONMENT
      "ASAN_OPTIONS=halt_on_error=1:detect_leaks=0:print_stacktrace=1")
  endif()
endif()
