from services.sim_devices.app import main

main()
