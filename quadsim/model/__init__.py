"""Layer 1, pure: the robot file, leg kinematics (FK/IK), the SG-90 servo law, stance sag, foot leveling, the scenario draw."""
