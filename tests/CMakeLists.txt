find_package(GTest REQUIRED)
include(GoogleTest)

# Each file in unit/ and verification/ is one test program; long/ holds the long
# validations, labelled "long" and excluded from the default CI run.
function(soydem_add_tests dir label)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  foreach(src ${srcs})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${dir}_${name} ${src})
    target_include_directories(${dir}_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${dir}_${name} PRIVATE soydem_lib GTest::gtest GTest::gtest_main)
    target_compile_definitions(${dir}_${name} PRIVATE
      SOYDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SOYDEM_BINARY="$<TARGET_FILE:soydem>")
    add_dependencies(${dir}_${name} soydem)
    # A long validation runs a full-scale rig on all cores (minutes to tens of minutes): two hours
    # allowed, and one at a time even under ctest -j (two OpenMP runs sharing two cores each ran
    # many times slower than alone).
    if(label STREQUAL "long")
      gtest_discover_tests(${dir}_${name} PROPERTIES LABELS ${label} TIMEOUT 7200 RUN_SERIAL TRUE DISCOVERY_TIMEOUT 60)
    else()
      gtest_discover_tests(${dir}_${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
    endif()
  endforeach()
endfunction()

soydem_add_tests(unit unit)
soydem_add_tests(verification verification)
soydem_add_tests(long long)
