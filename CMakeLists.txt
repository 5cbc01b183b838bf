cmake_minimum_required(VERSION 3.20)
project(soydem VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
option(SOYDEM_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
# AddressSanitizer + UndefinedBehaviorSanitizer for every target (a developer's build: about 3x
# slower; docs/verification.md, "Memory and undefined-behaviour checks").
option(SOYDEM_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(SOYDEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenMP REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 QUIET)

# The library: every subsystem under src/ except the command-line front end.
file(GLOB_RECURSE SOYDEM_LIB_SOURCES CONFIGURE_DEPENDS
  src/shapes/*.cpp src/contact/*.cpp src/geometry/*.cpp src/engine/*.cpp
  src/rigs/*.cpp src/io/*.cpp)
add_library(soydem_lib STATIC ${SOYDEM_LIB_SOURCES})
target_include_directories(soydem_lib PUBLIC include PRIVATE src)
target_compile_definitions(soydem_lib PUBLIC SOYDEM_VERSION="${PROJECT_VERSION}")
target_link_libraries(soydem_lib PUBLIC Eigen3::Eigen yaml-cpp fmt::fmt OpenMP::OpenMP_CXX
  nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(soydem_lib SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_compile_options(soydem_lib PRIVATE -Wall -Wextra)
# std::sqrt without errno (never read here): the contact laws' lane loop then becomes vector
# roots (src/contact/contact_lanes.hpp); the roots' values are the same.
target_compile_options(soydem_lib PRIVATE -fno-math-errno)
if(SOYDEM_NATIVE)
  target_compile_options(soydem_lib PUBLIC -march=native)
endif()

# The command-line program. Sub-commands register themselves (src/cli/commands.hpp),
# so their sources are compiled straight into the executable.
file(GLOB SOYDEM_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
add_executable(soydem ${SOYDEM_CLI_SOURCES})
target_include_directories(soydem PRIVATE src)
target_link_libraries(soydem PRIVATE soydem_lib)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

find_package(benchmark QUIET)
add_subdirectory(bench)
