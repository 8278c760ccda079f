# Jetson boards (Nano: Cortex-A57, Orin: Cortex-A78AE): same capacities as the
# host so a plan computed on the host is the plan flown on the vehicle.
set(DQP_MAX_CELLS 65536 CACHE STRING "Grid cell capacity (x*y*z)")
set(DQP_MAX_PATH 8192 CACHE STRING "Waypoint capacity of one path")
set(DQP_MAX_EPISODES 5000 CACHE STRING "Q-learning episode capacity (training hard cap)")
set(DQP_MAX_TREE 8192 CACHE STRING "RRT tree node capacity")
set(DQP_CORE_FRAME_LIMIT 4096 CACHE STRING "Largest stack frame allowed in core, bytes")
