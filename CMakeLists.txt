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
# Sanitizers for every target of ours, e.g. -DINNERMOUTH_SANITIZE=address,undefined
# (docs/reliability.md): any report ends the process with an error.
set(INNERMOUTH_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list for every target (empty: none)")
# libFuzzer harnesses (fuzz/*.cpp -> build/fuzz_<name>); needs clang. The
# layers get coverage instrumentation, the harnesses libFuzzer's main.
option(INNERMOUTH_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang only)" OFF)
if(INNERMOUTH_SANITIZE)
  add_compile_options(-fsanitize=${INNERMOUTH_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${INNERMOUTH_SANITIZE})
endif()
if(INNERMOUTH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "INNERMOUTH_FUZZ needs clang (cmake -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Vulkan REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs photo calib3d)
find_package(glm REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenImageIO REQUIRED)  # image headers are read before decoding (size limits)
find_package(PNG REQUIRED)          # libpng's error handlers, quiet (src/core/image.cpp)
find_package(TinyGLTF REQUIRED)     # glTF animations (synthetic speaker, loaders) and teeth models
find_package(dlib REQUIRED)           # 68-point face landmarks on the teeth photo (shape predictor from libdlib-data)
find_program(GLSLC glslc REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)  # checksums of packed databases
# FFmpeg's libraries (Debian libavformat-dev ...; H.264 through libx264, AAC
# through FFmpeg's own encoder): MP4 video out of rendered frames.
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil libswscale libswresample)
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
target_compile_options(innermouth_warnings INTERFACE -Wall -Wextra -Wno-missing-field-initializers
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)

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

# --- Layers ------------------------------------------------------------------
# One static library per folder of src/, in the order of the README's layout
# section; each links only layers below it. A layer's headers are reachable
# only through an include root of its own (build/include/<layer>/<layer> ->
# src/<layer>), which its target publishes to the layers that link it, so an
# include of a header from a layer above (or beside, unlinked) does not
# compile: "fatal error: model/tongue_model.h: No such file or directory".
set(INNERMOUTH_INCLUDE_ROOTS ${CMAKE_BINARY_DIR}/include)
function(innermouth_layer name)
  cmake_parse_arguments(L "" "" "DEPS;LIBS;PRIVATE_LIBS;EXTRA" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${name}/*.cpp)
  add_library(im_${name} STATIC ${srcs} ${L_EXTRA})
  set(root ${INNERMOUTH_INCLUDE_ROOTS}/${name})
  file(MAKE_DIRECTORY ${root})
  if(NOT EXISTS ${root}/${name})
    file(CREATE_LINK ${CMAKE_SOURCE_DIR}/src/${name} ${root}/${name} SYMBOLIC)
  endif()
  target_include_directories(im_${name} PUBLIC ${root})
  list(TRANSFORM L_DEPS PREPEND im_)
  target_link_libraries(im_${name} PUBLIC ${L_DEPS} ${L_LIBS} PRIVATE ${L_PRIVATE_LIBS} innermouth_warnings)
  # The fast CPU reference picks its path at run time (AVX-512 VNNI, AVX-VNNI,
  # AVX2 or scalar, per-function target attributes), so the binaries run on any
  # x86-64; INNERMOUTH_NATIVE tunes everything for this CPU.
  if(INNERMOUTH_NATIVE)
    target_compile_options(im_${name} PRIVATE -march=native)
  endif()
endfunction()

innermouth_layer(core
  LIBS ${OpenCV_LIBS} glm::glm nlohmann_json::nlohmann_json Threads::Threads OpenImageIO::OpenImageIO PNG::PNG)
# The GLSL/C++ config headers (shaders/*_config.h: layouts and limits shared
# by a shader and its C++ side, no code) are reachable from every layer.
target_include_directories(im_core PUBLIC ${CMAKE_SOURCE_DIR}/shaders)
innermouth_layer(vk DEPS core LIBS Vulkan::Vulkan EXTRA ${EMBED_CPP})
innermouth_layer(pack DEPS core LIBS PkgConfig::XXHASH)
innermouth_layer(formats DEPS core LIBS TinyGLTF::TinyGLTF)
innermouth_layer(phonetics DEPS core LIBS ${POCKETSPHINX_LIBRARIES} ${FLITE_LIBRARIES})
target_include_directories(im_phonetics PUBLIC ${FLITE_INCLUDE_DIR})
target_include_directories(im_phonetics SYSTEM PRIVATE ${POCKETSPHINX_INCLUDE_DIRS})
innermouth_layer(mouthdb DEPS core pack)
innermouth_layer(tonguedb DEPS core pack phonetics)
innermouth_layer(detail DEPS core vk mouthdb LIBS Eigen3::Eigen)
innermouth_layer(teeth DEPS core formats PRIVATE_LIBS dlib::dlib)
innermouth_layer(model DEPS core formats tonguedb teeth)  # tonguedb: what a tongue pixel is and its luma
innermouth_layer(raster DEPS core vk formats)
innermouth_layer(composite DEPS core vk mouthdb)
# The mouth crop/paste references must compute their coordinates with
# separate IEEE multiplies and adds, as the shaders do (`precise`): GCC's
# default for C++ (-ffp-contract=fast) would fuse them into FMAs wherever the
# target has them (INNERMOUTH_NATIVE).
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/composite/mouth_warp.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
innermouth_layer(synth DEPS core formats phonetics mouthdb tonguedb)
innermouth_layer(example DEPS core mouthdb)
innermouth_layer(video DEPS core LIBS PkgConfig::FFMPEG)
innermouth_layer(preview DEPS core vk formats phonetics tonguedb teeth model raster composite)
innermouth_layer(pipeline DEPS core vk pack formats phonetics mouthdb tonguedb detail teeth model raster composite
                 synth example video preview)
# Everything the CLI, the benchmarks and the tests may call.
add_library(innermouth_all INTERFACE)
target_link_libraries(innermouth_all INTERFACE im_pipeline)

file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
add_executable(innermouth ${CLI_SOURCES})
target_link_libraries(innermouth PRIVATE innermouth_all CLI11::CLI11 innermouth_warnings)
file(MAKE_DIRECTORY ${INNERMOUTH_INCLUDE_ROOTS}/cli)
if(NOT EXISTS ${INNERMOUTH_INCLUDE_ROOTS}/cli/cli)
  file(CREATE_LINK ${CMAKE_SOURCE_DIR}/src/cli ${INNERMOUTH_INCLUDE_ROOTS}/cli/cli SYMBOLIC)
endif()
target_include_directories(innermouth PRIVATE ${INNERMOUTH_INCLUDE_ROOTS}/cli)
set_target_properties(innermouth PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
add_executable(innermouth-bench ${BENCH_SOURCES})
target_link_libraries(innermouth-bench PRIVATE innermouth_all CLI11::CLI11 innermouth_warnings)
set_target_properties(innermouth-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Our Poisson solve against OpenCV's seamlessClone on real photos (docs/seamless.md).
add_executable(seamless_compare ${CMAKE_SOURCE_DIR}/tools/seamless_compare.cpp)
target_link_libraries(seamless_compare PRIVATE im_detail innermouth_warnings)
set_target_properties(seamless_compare PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(INNERMOUTH_FUZZ)
  file(GLOB FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/fuzz/*.cpp)
  add_custom_target(fuzzers)
  foreach(src ${FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE im_core im_pack im_formats im_phonetics im_mouthdb im_tonguedb innermouth_warnings)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
    add_dependencies(fuzzers ${name})
  endforeach()
  # The seed corpora, written from the synthetic speaker (tools/fuzz.sh).
  add_executable(innermouth-fuzz-seeds ${CMAKE_SOURCE_DIR}/fuzz/seeds/make_seeds.cpp)
  target_link_libraries(innermouth-fuzz-seeds PRIVATE im_synth innermouth_warnings)
  set_target_properties(innermouth-fuzz-seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
  add_dependencies(fuzzers innermouth-fuzz-seeds)
endif()

if(INNERMOUTH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
  add_executable(innermouth-tests ${TEST_SOURCES})
  target_link_libraries(innermouth-tests PRIVATE innermouth_all GTest::gtest innermouth_warnings)
  target_compile_definitions(innermouth-tests PRIVATE
    INNERMOUTH_CLI="$<TARGET_FILE:innermouth>" INNERMOUTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(innermouth-tests innermouth)
  gtest_discover_tests(innermouth-tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

  # The tests of the host layers alone (no Vulkan, no detail layer, no CLI):
  # what the sanitizer tree builds and runs in CI (docs/reliability.md).
  set(HOST_TESTS core_util syllables timings planner tongue_db synth_mouth head_gltf teeth_photo teeth_extract
                 rig teeth_model)
  list(TRANSFORM HOST_TESTS PREPEND ${CMAKE_SOURCE_DIR}/tests/test_)
  list(TRANSFORM HOST_TESTS APPEND .cpp)
  add_executable(innermouth-host-tests EXCLUDE_FROM_ALL ${CMAKE_SOURCE_DIR}/tests/main.cpp ${HOST_TESTS})
  target_link_libraries(innermouth-host-tests PRIVATE im_core im_pack im_formats im_phonetics im_mouthdb im_tonguedb
                        im_synth im_teeth im_model GTest::gtest innermouth_warnings)
  target_compile_definitions(innermouth-host-tests PRIVATE INNERMOUTH_HOST_TESTS INNERMOUTH_CLI=""
                             INNERMOUTH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  set_target_properties(innermouth-host-tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

  # In the normal tree, ctest also runs the sanitizer tree's checks
  # (build-san/, clang with ASan and UBSan; tools/setup.sh builds it): the
  # host tests, and every fuzz harness for 20 s on its seeds and the corpus
  # it has found so far.
  if(NOT INNERMOUTH_SANITIZE AND NOT INNERMOUTH_FUZZ)
    add_test(NAME sanitized.build COMMAND bash ${CMAKE_SOURCE_DIR}/tools/fuzz.sh --prepare)
    set_tests_properties(sanitized.build PROPERTIES FIXTURES_SETUP sanitized TIMEOUT 1800)
    add_test(NAME sanitized.host-tests COMMAND bash ${CMAKE_SOURCE_DIR}/tools/sanitized_tests.sh)
    set_tests_properties(sanitized.host-tests PROPERTIES FIXTURES_REQUIRED sanitized TIMEOUT 1200)
    file(GLOB FUZZ_HARNESSES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/fuzz/fuzz_*.cpp)
    foreach(src ${FUZZ_HARNESSES})
      get_filename_component(name ${src} NAME_WE)
      string(REPLACE "fuzz_" "" target ${name})
      add_test(NAME fuzz.smoke.${target} COMMAND bash ${CMAKE_SOURCE_DIR}/tools/fuzz.sh ${target} 20)
      set_tests_properties(fuzz.smoke.${target} PROPERTIES FIXTURES_REQUIRED sanitized TIMEOUT 300)
    endforeach()
  endif()
endif()
