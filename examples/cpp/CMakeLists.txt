# A program built against an installed TurboADMM:
#   cmake --install build --prefix P
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=P && cmake --build build-example
#   build-example/swap_example
cmake_minimum_required(VERSION 3.20)
project(turboadmm_swap_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(turboadmm 0.2 REQUIRED)
add_executable(swap_example main.cpp)
target_link_libraries(swap_example PRIVATE turboadmm::turboadmm)
