file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE soydem_lib)
  # Google Benchmark is optional: benches that use it fall back to a plain timer without it.
  if(TARGET benchmark::benchmark)
    target_link_libraries(${name} PRIVATE benchmark::benchmark)
    target_compile_definitions(${name} PRIVATE SOYDEM_HAVE_BENCHMARK=1)
  endif()
endforeach()

# The benchmark's argument checks (no timing): a run of no steps would print 0/0 rates.
if(BUILD_TESTING)
  add_test(NAME BenchPile.RejectsZeroTimedSteps COMMAND bench_pile --steps 0)
  set_tests_properties(BenchPile.RejectsZeroTimedSteps PROPERTIES LABELS unit
                       PASS_REGULAR_EXPRESSION "--steps must be at least 1")
  add_test(NAME BenchPile.RejectsANonPositiveSkin COMMAND bench_pile --skin 0)
  set_tests_properties(BenchPile.RejectsANonPositiveSkin PROPERTIES LABELS unit
                       PASS_REGULAR_EXPRESSION "--skin must be a positive length in mm")
endif()
