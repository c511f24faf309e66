# sintonia_vrft: pure VRFT methods, reference-model designers, diagnostics (std + Eigen only).
add_library(sintonia_vrft STATIC
  src/streaming_least_squares.cc
  src/kernels_select.cc
  src/vrft.cc
  src/design.cc
  src/engine.cc
  src/lane_pair.cc
  src/reference_models.cc
  src/reference_kind.cc)
target_sources(sintonia_vrft PUBLIC FILE_SET HEADERS BASE_DIRS include FILES
  include/sintonia/vrft/design.h
  include/sintonia/vrft/limits.h
  include/sintonia/vrft/reference_kind.h
  include/sintonia/vrft/reference_models.h
  include/sintonia/vrft/result.h
  include/sintonia/vrft/streaming_least_squares.h
  include/sintonia/vrft/vrft.h)
target_link_libraries(sintonia_vrft PUBLIC sintonia_signal sintonia_control Eigen3::Eigen)
sintonia_strict(sintonia_vrft)
# Installed for other projects as Sintonia::vrft (the top-level CMakeLists.txt exports it).
set_target_properties(sintonia_vrft PROPERTIES EXPORT_NAME vrft)
install(TARGETS sintonia_vrft EXPORT SintoniaTargets ARCHIVE DESTINATION lib FILE_SET HEADERS DESTINATION include)

# The engine's SIMD kernels (src/kernels.h) are compiled once per instruction set, each into its
# own namespace; kernels_select.cc picks one at run time, so the library runs on any CPU of the
# architecture and uses AVX-512 where there is one.
set(kernel_isas generic)
set(kernel_flags_generic "")
set(kernel_lanes_generic 2)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  list(APPEND kernel_isas avx2 avx512)
  set(kernel_flags_avx2 -mavx2 -mfma)
  set(kernel_lanes_avx2 4)
  # -mtune only orders and picks instructions (every AVX-512 CPU runs the result): 2-8 % faster
  # designs than the generic tuning, BENCHMARKS.md.
  set(kernel_flags_avx512 -mavx512f -mavx512dq -mavx512vl -mfma -mtune=icelake-server)
  set(kernel_lanes_avx512 8)
  target_compile_definitions(sintonia_vrft PRIVATE SINTONIA_KERNELS_X86)
endif()
foreach(isa IN LISTS kernel_isas)
  add_library(sintonia_vrft_kernels_${isa} OBJECT src/kernels.cc)
  target_compile_definitions(sintonia_vrft_kernels_${isa} PRIVATE SINTONIA_KERNEL_ISA=${isa}
                                                             SINTONIA_KERNEL_LANES=${kernel_lanes_${isa}})
  # -Wno-psabi: vectors pass between internal functions only, never across an ABI boundary.
  target_compile_options(sintonia_vrft_kernels_${isa} PRIVATE ${kernel_flags_${isa}} -Wno-psabi)
  sintonia_strict(sintonia_vrft_kernels_${isa})
  target_sources(sintonia_vrft PRIVATE $<TARGET_OBJECTS:sintonia_vrft_kernels_${isa}>)
endforeach()

# sintonia_vrft_sim: closed-loop simulation around the plantsim plants (still pure: no transport).
add_library(sintonia_vrft_sim STATIC src/closed_loop.cc)
target_sources(sintonia_vrft_sim PUBLIC FILE_SET HEADERS BASE_DIRS include FILES
  include/sintonia/vrft/closed_loop.h)
target_link_libraries(sintonia_vrft_sim PUBLIC sintonia_vrft sintonia_plantsim_core)
sintonia_strict(sintonia_vrft_sim)

sintonia_gtest(vrft_test unit
  test/standard_vrft_test.cc
  test/reference_models_test.cc
  test/reference_kind_test.cc
  test/methods_test.cc
  test/bad_input_test.cc
  test/streaming_least_squares_test.cc
  test/kernels_test.cc)
target_link_libraries(vrft_test PRIVATE sintonia_vrft)
target_include_directories(vrft_test PRIVATE src)  # kernels.h, private to the library

sintonia_gtest(vrft_closed_loop_test unit
  test/quadcopter_test.cc
  test/lpv_cases_test.cc
  test/ups_test.cc)
target_link_libraries(vrft_closed_loop_test PRIVATE sintonia_vrft_sim)

# Benchmark (not a test): bench_vrft, see bench/bench_vrft.cc.
add_executable(bench_vrft bench/bench_vrft.cc)
target_link_libraries(bench_vrft PRIVATE sintonia_vrft benchmark::benchmark)
target_include_directories(bench_vrft PRIVATE src)  # kernels.h, for the filter kernel's benchmark
sintonia_strict(bench_vrft)
