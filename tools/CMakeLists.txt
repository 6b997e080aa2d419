# Programs that use several modules; each has a folder of its own.
add_subdirectory(teleassist)
