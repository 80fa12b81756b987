cmake_minimum_required(VERSION 3.25)
project(innermouth VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(INNERMOUTH_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(INNERMOUTH_NATIVE "Compile the CPU paths for the build machine (-march=native)" OFF)

find_package(Vulkan REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs photo)
find_package(glm REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenImageIO REQUIRED)  # image headers are read before decoding (size limits)
find_package(TinyGLTF REQUIRED)     # glTF animations (synthetic speaker, loaders) and teeth models
find_package(dlib REQUIRED)           # 68-point face landmarks on the teeth photo (shape predictor from libdlib-data)
find_program(GLSLC glslc REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)  # checksums of packed databases
# flite (Debian flite1-dev): text -> words -> syllables -> phones with times,
# for `innermouth plan --text` (timings without a hand-written syllable file).
find_path(FLITE_INCLUDE_DIR flite/flite.h REQUIRED)
# pocketsphinx (Debian libpocketsphinx-dev + pocketsphinx-en-us): aligns a real
# recording to its known text for `innermouth plan --audio WAV --text ...`.
# (Found by hand: Debian's pocketsphinx.pc names /usr/include/sphinxbase, but
# the headers are installed under the multiarch include directory.)
find_path(POCKETSPHINX_INCLUDE_DIR pocketsphinx.h PATH_SUFFIXES pocketsphinx REQUIRED)
find_path(SPHINXBASE_INCLUDE_DIR sphinxbase/cmd_ln.h PATHS /usr/include/${CMAKE_LIBRARY_ARCHITECTURE} REQUIRED)
find_library(POCKETSPHINX_LIB pocketsphinx REQUIRED)
find_library(SPHINXBASE_LIB sphinxbase REQUIRED)
set(POCKETSPHINX_INCLUDE_DIRS ${POCKETSPHINX_INCLUDE_DIR} ${SPHINXBASE_INCLUDE_DIR} ${SPHINXBASE_INCLUDE_DIR}/sphinxbase)
set(POCKETSPHINX_LIBRARIES ${POCKETSPHINX_LIB} ${SPHINXBASE_LIB})
foreach(lib flite_cmu_us_kal flite_usenglish flite_cmulex flite)
  find_library(FLITE_${lib} ${lib} REQUIRED)
  list(APPEND FLITE_LIBRARIES ${FLITE_${lib}})
endforeach()

# Warnings on an INTERFACE target so every target of ours gets the same ones.
add_library(innermouth_warnings INTERFACE)
# -Wno-restrict: GCC 12 reports a false -Wrestrict on std::string operator+ at
# -O2/-O3 (GCC bug 105329); it fires in several files on ordinary concatenation.
target_compile_options(innermouth_warnings INTERFACE -Wall -Wextra -Wno-missing-field-initializers -Wno-restrict)

# --- Shaders: GLSL -> SPIR-V in the build tree -> embedded C++ arrays --------
file(GLOB SHADER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/*.comp
     ${CMAKE_SOURCE_DIR}/shaders/*.vert ${CMAKE_SOURCE_DIR}/shaders/*.frag)
file(GLOB SHADER_HEADERS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/*.h ${CMAKE_SOURCE_DIR}/shaders/*.glsl)
set(SPIRV_DIR ${CMAKE_BINARY_DIR}/spirv)
set(SPIRV_FILES "")
foreach(src ${SHADER_SOURCES})
  get_filename_component(name ${src} NAME)
  set(out ${SPIRV_DIR}/${name}.spv)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${SPIRV_DIR}
    COMMAND ${GLSLC} --target-env=vulkan1.2 -O -I${CMAKE_SOURCE_DIR}/shaders -I${CMAKE_SOURCE_DIR}/src ${src} -o ${out}
    DEPENDS ${src} ${SHADER_HEADERS}
    COMMENT "glslc ${name}" VERBATIM)
  list(APPEND SPIRV_FILES ${out})
endforeach()
set(EMBED_CPP ${CMAKE_BINARY_DIR}/generated/shaders_embedded.cpp)
add_custom_command(OUTPUT ${EMBED_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${EMBED_CPP} "-DFILES=${SPIRV_FILES}" -P ${CMAKE_SOURCE_DIR}/cmake/embed_spirv.cmake
  DEPENDS ${SPIRV_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_spirv.cmake
  COMMENT "Embedding SPIR-V" VERBATIM)

# --- Core library -----------------------------------------------------------
file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
list(FILTER CORE_SOURCES EXCLUDE REGEX "/src/cli/")
add_library(innermouth_core STATIC ${CORE_SOURCES} ${EMBED_CPP})
target_include_directories(innermouth_core PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/shaders ${FLITE_INCLUDE_DIR})
target_include_directories(innermouth_core SYSTEM PRIVATE ${POCKETSPHINX_INCLUDE_DIRS})
target_link_libraries(innermouth_core
  PUBLIC Vulkan::Vulkan ${OpenCV_LIBS} glm::glm nlohmann_json::nlohmann_json Threads::Threads Eigen3::Eigen OpenImageIO::OpenImageIO
         TinyGLTF::TinyGLTF PkgConfig::XXHASH ${POCKETSPHINX_LIBRARIES} ${FLITE_LIBRARIES}
  PRIVATE dlib::dlib innermouth_warnings)
# The fast CPU reference picks AVX2 at run time (function multiversioning), so
# the binaries run on any x86-64; INNERMOUTH_NATIVE tunes everything for this CPU.
if(INNERMOUTH_NATIVE)
  target_compile_options(innermouth_core PRIVATE -march=native)
endif()

file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
add_executable(innermouth ${CLI_SOURCES})
target_link_libraries(innermouth PRIVATE innermouth_core CLI11::CLI11 innermouth_warnings)
set_target_properties(innermouth PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
add_executable(innermouth-bench ${BENCH_SOURCES})
target_link_libraries(innermouth-bench PRIVATE innermouth_core CLI11::CLI11 innermouth_warnings)
set_target_properties(innermouth-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(INNERMOUTH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
  add_executable(innermouth-tests ${TEST_SOURCES})
  target_link_libraries(innermouth-tests PRIVATE innermouth_core GTest::gtest innermouth_warnings)
  target_compile_definitions(innermouth-tests PRIVATE
    INNERMOUTH_CLI="$<TARGET_FILE:innermouth>" INNERMOUTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(innermouth-tests innermouth)
  gtest_discover_tests(innermouth-tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endif()
