"""The runtime: problem generator, performance element and critic, in the simulator."""
