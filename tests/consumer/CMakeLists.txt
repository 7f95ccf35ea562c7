# A downstream project: proves that an installed TurboADMM is usable via find_package.
cmake_minimum_required(VERSION 3.20)
project(turboadmm_consumer LANGUAGES CXX)
find_package(turboadmm 0.2 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE turboadmm::turboadmm)
