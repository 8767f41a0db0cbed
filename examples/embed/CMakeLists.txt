# Embedding handtrack in your own program (docs/embedding.md): configure with
#   cmake -S examples/embed -B build-embed -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.22)
project(handtrack_embed LANGUAGES CXX)

find_package(handtrack 0.1 REQUIRED)

add_executable(track_folder track_folder.cc)
target_link_libraries(track_folder PRIVATE handtrack::runtime)
