# A project outside pto that uses the installed package, as a robot's task layer would
# (tests/install_consumer_test.sh builds it against a fresh `cmake --install`).
cmake_minimum_required(VERSION 3.22)
project(pto_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)

find_package(pto 0.1 CONFIG REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE pto::client)
