# Host board: capacities for desktop planning, benchmarks and the simulator.
# 256 x 256 cells covers a 64 m map at 0.25 m, a 128 m map at 0.5 m.
set(DQP_MAX_CELLS 65536 CACHE STRING "Grid cell capacity (x*y*z)")
set(DQP_MAX_PATH 8192 CACHE STRING "Waypoint capacity of one path")
set(DQP_MAX_EPISODES 5000 CACHE STRING "Q-learning episode capacity (training hard cap)")
set(DQP_MAX_TREE 8192 CACHE STRING "RRT tree node capacity")
set(DQP_CORE_FRAME_LIMIT 4096 CACHE STRING "Largest stack frame allowed in core, bytes")
