cmake_minimum_required(VERSION 3.16)
project(tfgcomp VERSION 1.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
option(TFGCOMP_SANITIZE "build the tests with AddressSanitizer and UBSan" OFF)

set(WARNINGS -Wall -Wextra -Werror -pedantic)
if(TFGCOMP_SANITIZE)
  set(SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
endif()

set(VECTORS ${CMAKE_CURRENT_SOURCE_DIR}/../tests/vectors/compensation.txt)
enable_testing()

# one library, both precisions side by side (tfg_comp_*_f32, tfg_comp_*_f64)
add_library(tfgcomp STATIC src/tfgcomp.c)
target_include_directories(tfgcomp PUBLIC include)
target_compile_options(tfgcomp PRIVATE ${WARNINGS} ${SANITIZE})

foreach(test test_vectors test_status)
  add_executable(${test} tests/${test}.c)
  target_link_libraries(${test} PRIVATE tfgcomp)
  target_compile_options(${test} PRIVATE ${WARNINGS} ${SANITIZE})
  target_link_options(${test} PRIVATE ${SANITIZE})
endforeach()

add_test(NAME vectors COMMAND test_vectors ${VECTORS} 1e-12 1e-6)

# the fuzz target, driven deterministically (make test); `make fuzz` runs it under libFuzzer
add_executable(fuzz_driver fuzz/fuzz_driver.c fuzz/fuzz_tfgcomp.c)
target_link_libraries(fuzz_driver PRIVATE tfgcomp)
target_compile_options(fuzz_driver PRIVATE ${WARNINGS} ${SANITIZE})
target_link_options(fuzz_driver PRIVATE ${SANITIZE})
add_test(NAME fuzz_smoke COMMAND fuzz_driver 200000)
add_test(NAME status COMMAND test_status)

# the header is usable from C++ (extern "C"), where a C++ compiler exists
include(CheckLanguage)
check_language(CXX)
if(CMAKE_CXX_COMPILER)
  enable_language(CXX)
  add_executable(test_cxx_header tests/test_cxx_header.cpp)
  target_link_libraries(test_cxx_header PRIVATE tfgcomp)
  target_compile_options(test_cxx_header PRIVATE -Wall -Wextra -Werror ${SANITIZE})
  target_link_options(test_cxx_header PRIVATE ${SANITIZE})
  add_test(NAME cxx_header COMMAND test_cxx_header)
endif()
