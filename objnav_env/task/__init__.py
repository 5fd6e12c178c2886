"""The ObjectNav task: the robot (actions, kinematics), one episode's rules (goal distance,
success, reward terms) and the one scorer of found decisions.
"""
