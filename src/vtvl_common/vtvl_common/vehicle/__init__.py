"""The vehicle model shared by the plant and the GNC design models (ROS-free).

``config`` (the vehicle schema), ``motor`` (RASP .eng thrust curves), ``massprops`` (variable mass, CG and
inertia) and ``aero`` (forces and moments of the finless airframe, 0-180 deg). The plant integrates them;
guidance and control linearise them (DESIGN.md §2: sim, nav, guidance and control never import each other).
"""
