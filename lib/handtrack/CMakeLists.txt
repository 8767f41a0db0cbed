# Modules bottom to top; a module links only the ones below it.
add_subdirectory(util)
add_subdirectory(geometry)
add_subdirectory(image)
add_subdirectory(hand)
add_subdirectory(render)
add_subdirectory(io)
add_subdirectory(dataset)
add_subdirectory(learn)
