"""Missions and the closed loop: mission plans and their flight, the one closed-loop engine, its
result, and the faults a run can inject."""
