cmake_minimum_required(VERSION 3.18)
project(hotbox VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(HOTBOX_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(HOTBOX_FUZZ "Build libFuzzer targets (needs clang)" OFF)

add_compile_options(-Wall -Wextra)
if(HOTBOX_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
pkg_check_modules(FFTW REQUIRED IMPORTED_TARGET fftw3)
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIB cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIB suitesparseconfig REQUIRED)
# OpenBLAS explicitly: CHOLMOD on Debian's reference BLAS is several times slower.
find_library(OPENBLAS_LIB NAMES openblas PATHS /usr/lib/x86_64-linux-gnu/openblas-pthread REQUIRED)
find_path(SUNDIALS_INCLUDE_DIR ida/ida.h REQUIRED)
find_library(SUNDIALS_IDA_LIB sundials_ida REQUIRED)
find_library(SUNDIALS_NVECSERIAL_LIB sundials_nvecserial REQUIRED)
# the reduced-order model (fem_rom.c): CVODE; its Newton systems by LAPACK's Cholesky
# (dpotrf_, from OpenBLAS: Debian's carries LAPACK), SUNDIALS' dense matrix and LU as the
# reference solver
include(CheckFunctionExists)
set(CMAKE_REQUIRED_LIBRARIES ${OPENBLAS_LIB})
check_function_exists(dpotrf_ HOTBOX_BLAS_HAS_LAPACK)
unset(CMAKE_REQUIRED_LIBRARIES)
if(NOT HOTBOX_BLAS_HAS_LAPACK)
  message(FATAL_ERROR "${OPENBLAS_LIB} has no LAPACK (dpotrf_), which fem_rom.c needs")
endif()
find_library(SUNDIALS_CVODE_LIB sundials_cvode REQUIRED)
find_library(SUNDIALS_DENSE_LIB sundials_sunlinsoldense REQUIRED)
find_library(SUNDIALS_DENSEMAT_LIB sundials_sunmatrixdense REQUIRED)
find_library(GSL_LIB gsl REQUIRED)
find_library(GSLCBLAS_LIB gslcblas REQUIRED)
find_library(CSV_LIB csv REQUIRED)
find_package(Threads REQUIRED) # the car types' calibrations side by side (fleet_calib.c)
# the FE assembly's element kernels in parallel (fem_assemble.c; serial without OpenMP)
find_package(OpenMP COMPONENTS C)

file(GLOB HOTBOX_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*/*.c)
# .msh / .bdf / .unv meshes through the Gmsh library (src/mesh/read_gmsh.c; Debian
# libgmsh-dev): built when found; without it mesh_import says so for those extensions
option(HOTBOX_GMSH "read .msh, .bdf, .unv meshes through the Gmsh library" ON)
if(HOTBOX_GMSH)
  find_path(GMSH_INCLUDE_DIR gmshc.h)
  find_library(GMSH_LIB gmsh)
  if(NOT GMSH_INCLUDE_DIR OR NOT GMSH_LIB)
    message(STATUS "Gmsh (gmshc.h, libgmsh) not found: .msh/.bdf/.unv import off")
    set(HOTBOX_GMSH OFF)
  endif()
endif()
if(NOT HOTBOX_GMSH)
  list(FILTER HOTBOX_LIB_SOURCES EXCLUDE REGEX "/src/mesh/read_gmsh\\.c$")
endif()
add_library(hotbox_lib STATIC ${HOTBOX_LIB_SOURCES})
set_target_properties(hotbox_lib PROPERTIES OUTPUT_NAME hotbox)
target_include_directories(hotbox_lib PUBLIC ${CMAKE_SOURCE_DIR}/src ${CHOLMOD_INCLUDE_DIR}
                                            ${SUNDIALS_INCLUDE_DIR})
target_compile_definitions(hotbox_lib PUBLIC _POSIX_C_SOURCE=200809L
                           HOTBOX_VERSION="${PROJECT_VERSION}")
target_link_libraries(hotbox_lib PUBLIC PkgConfig::ASSIMP PkgConfig::INIH PkgConfig::PLPLOT PkgConfig::FFTW ${CHOLMOD_LIB}
                      ${SUITESPARSECONFIG_LIB} ${OPENBLAS_LIB} ${SUNDIALS_IDA_LIB}
                      ${SUNDIALS_CVODE_LIB} ${SUNDIALS_DENSE_LIB} ${SUNDIALS_DENSEMAT_LIB}
                      ${SUNDIALS_NVECSERIAL_LIB} ${GSL_LIB} ${OPENBLAS_LIB} ${CSV_LIB} Threads::Threads m)
if(OpenMP_C_FOUND)
  target_link_libraries(hotbox_lib PUBLIC OpenMP::OpenMP_C)
endif()
if(HOTBOX_GMSH)
  target_include_directories(hotbox_lib PUBLIC ${GMSH_INCLUDE_DIR})
  target_link_libraries(hotbox_lib PUBLIC ${GMSH_LIB})
  target_compile_definitions(hotbox_lib PUBLIC HOTBOX_GMSH=1)
endif()

# hotbox study under mpirun (README "Studies"): optional, OpenMPI from Debian
option(HOTBOX_MPI "build hotbox study with MPI (OpenMPI)" OFF)
if(HOTBOX_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
  target_link_libraries(hotbox_lib PUBLIC MPI::MPI_C)
  target_compile_definitions(hotbox_lib PUBLIC HOTBOX_MPI=1)
  # [solver] method = amg: hypre's BoomerAMG (Debian libhypre-dev, an MPI library)
  find_path(HYPRE_INCLUDE_DIR HYPRE.h PATH_SUFFIXES hypre REQUIRED)
  find_library(HYPRE_LIB HYPRE REQUIRED)
  target_include_directories(hotbox_lib PRIVATE ${HYPRE_INCLUDE_DIR})
  target_link_libraries(hotbox_lib PUBLIC ${HYPRE_LIB})
  target_compile_definitions(hotbox_lib PUBLIC HOTBOX_AMG=1)
endif()

add_executable(hotbox src/hotbox.c)
target_link_libraries(hotbox PRIVATE hotbox_lib)

enable_testing()
# The tests' environment. Sanitizer builds: OpenMPI's own allocations from MPI_Init (started
# for hypre's AMG) are suppressed by tests/lsan.supp; full unwinding lets the suppression see
# the MPI frames through the uninstrumented libraries.
set(HOTBOX_TEST_ENV "HOTBOX=$<TARGET_FILE:hotbox>;HOTBOX_SRC=${CMAKE_SOURCE_DIR};HOTBOX_BUILD=${CMAKE_BINARY_DIR}")
if(HOTBOX_SANITIZE)
  list(APPEND HOTBOX_TEST_ENV "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/tests/lsan.supp"
       "ASAN_OPTIONS=fast_unwind_on_malloc=0")
endif()
# Every tests/test_*.c is one ctest test (an executable that exits non-zero on failure).
file(GLOB HOTBOX_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/test_*.c)
foreach(src ${HOTBOX_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE hotbox_lib)
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests)
  set_tests_properties(${name} PROPERTIES TIMEOUT 900
    ENVIRONMENT "${HOTBOX_TEST_ENV}")
endforeach()
# The steady fem tests again through AMG-PCG ([solver] method = amg): each field within 1e-6 K
# of the direct solve's, and the tests' own checks on it (tests/fem_testutil.h)
if(HOTBOX_MPI)
  foreach(name test_fem_slab test_fem_manufactured test_fem_pair test_fem_radiation
               test_fem_cylinder test_fem_lumped)
    add_test(NAME ${name}_amg COMMAND ${name} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests)
    set_tests_properties(${name}_amg PROPERTIES TIMEOUT 900 ENVIRONMENT
      "HOTBOX_TEST_FEM_METHOD=amg;${HOTBOX_TEST_ENV}")
  endforeach()
endif()
# without OpenMP the assembly is serial and test_fem_threads has nothing to compare
set_tests_properties(test_fem_threads PROPERTIES SKIP_RETURN_CODE 77)
# the CalculiX cross-checks exit 77 when ccx is not on PATH: reported as skipped, not passed
set_tests_properties(test_fem_ccx test_fem_transient_ccx PROPERTIES SKIP_RETURN_CODE 77)
# The fleet tests share the ROM stored in fleet-test-cache: built by the first, loaded by the rest
set_tests_properties(test_fleet_synth test_fleet_compare test_diag_indep test_run_rom
  PROPERTIES RESOURCE_LOCK fleet_cache)
# seven calibrations of 15-35 sensor-model simulations each (about 2 min; the first run builds the ROM)
set_tests_properties(test_fleet_compare PROPERTIES TIMEOUT 1800)
# two diagnoses of 16 sensors x 8 days of an independent model (about 5 min; the calibration
# of a misfitting model takes 15-30 iterations)
set_tests_properties(test_diag_indep PROPERTIES TIMEOUT 1800)
# Shell-level tests of the command-line program: tests/cli_*.sh
file(GLOB HOTBOX_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/cli_*.sh)
foreach(src ${HOTBOX_CLI_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME ${name} COMMAND bash ${src} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests)
  set_tests_properties(${name} PROPERTIES TIMEOUT 900
    ENVIRONMENT "${HOTBOX_TEST_ENV}")
endforeach()

# The bad-input catalogue: tests/bad_inputs/catalogue.tsv run by tests/bad_inputs/run.sh
add_test(NAME bad_inputs COMMAND bash ${CMAKE_SOURCE_DIR}/tests/bad_inputs/run.sh
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests)
set_tests_properties(bad_inputs PROPERTIES TIMEOUT 900 ENVIRONMENT "${HOTBOX_TEST_ENV}")

# Benchmarks and validation records (not tests): tests/bench/bench_*.c, validate_*.c, run by
# tests/bench/*.sh
file(GLOB HOTBOX_BENCHES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/bench/bench_*.c
     ${CMAKE_SOURCE_DIR}/tests/bench/validate_*.c)
foreach(src ${HOTBOX_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE hotbox_lib)
endforeach()

if(HOTBOX_FUZZ)
  # Instrument the library itself (coverage feedback + ASan/UBSan inside src/), not only the
  # fuzz drivers. Everything linking hotbox_lib then needs the sanitizer runtimes (INTERFACE).
  target_compile_options(hotbox_lib PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(hotbox_lib INTERFACE -fsanitize=address,undefined)
  file(GLOB HOTBOX_FUZZERS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_*.c)
  foreach(src ${HOTBOX_FUZZERS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE hotbox_lib)
  endforeach()
endif()
