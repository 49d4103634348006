# SPDX-License-Identifier: BSD-3-Clause
# libFuzzer targets (clang: configure with -DCMAKE_CXX_COMPILER=clang++ -DTSM_FUZZ=ON;
# scripts/fuzz does it). Seed corpora in tests/fuzz/corpus/TARGET/.
set(index 1)
foreach(name IN LISTS TSM_FUZZ_TARGETS)
  add_executable(fuzz_${name} fuzz_readers.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE TSM_FUZZ_TARGET=${index})
  target_link_libraries(fuzz_${name} PRIVATE tsm)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  math(EXPR index "${index} + 1")
endforeach()
