# Cross-build of libtfgcomp for a Cortex-M4F with Debian's gcc-arm-none-eabi and newlib, its tests run
# under qemu-system-arm (mps2-an386, semihosting): cmake -S c -B build/m4 -DCMAKE_TOOLCHAIN_FILE=c/target/arm-none-eabi.cmake
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR cortex-m4)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
# -ffp-contract=fast: a·b + c becomes one VFMA, as it would in a firmware build. TFGCOMP_OPTIMIZE
# (-O2 unless given on the first configure) is the optimisation of the library and its programs.
set(TFGCOMP_OPTIMIZE "-O2" CACHE STRING "optimisation flag of the target build")
set(CMAKE_C_FLAGS_INIT "-mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb -ffp-contract=fast ${TFGCOMP_OPTIMIZE}")
set(CMAKE_EXE_LINKER_FLAGS_INIT
    "-T${CMAKE_CURRENT_LIST_DIR}/mps2_an386.ld -nostartfiles --specs=rdimon.specs")
set(CMAKE_CROSSCOMPILING_EMULATOR ${CMAKE_CURRENT_LIST_DIR}/run-qemu)
