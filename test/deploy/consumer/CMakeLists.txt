# A program of another project that uses the installed teleassist package
# (test/deploy/consumer_test.sh, docs/deploy.md "Using the libraries").
cmake_minimum_required(VERSION 3.25)
project(teleassist_consumer LANGUAGES CXX)
find_package(teleassist 0.1 REQUIRED)
add_executable(classify_symbols main.cpp)
target_link_libraries(classify_symbols PRIVATE teleassist::classifier_service)
