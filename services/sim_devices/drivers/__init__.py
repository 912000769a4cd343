"""The simulated robot behind the fake controller (the fakes themselves live with the
drivers they fake: services/robot_gateway/drivers/fake_omnicore.py and
services/tactile_gateway/drivers/fake_pads.py)."""
