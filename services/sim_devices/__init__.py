"""The simulated cell's devices: the controller and the pads the hardware drivers talk to.

A fake OmniCore (EGM peer and RWS 2.0 endpoint) and fake pads (pad wire format over UDP) on
127.0.0.1, fed by the simulated cell instead of integrating anything themselves: EGM
targets become `sim/cmd` moves, `sim/robot` becomes the EGM feedback and the gripper's
feedback input, `sim/pads` becomes raw counts through the inverse of the pads' calibration
file. With it the robot gateway runs its ABB driver and the tactile gateway its pads driver
on the simulated physics: the whole production path, devices aside.
"""
