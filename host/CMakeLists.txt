# The host side of windworn: the simulation as a library (sim/: OpenCL context, simulation
# driver, scenes and their kernel parameters) and the command line on top of it (cli/: one file
# per subcommand and the `windworn` executable).
add_subdirectory(sim)
add_subdirectory(cli)
