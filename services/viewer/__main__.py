from services.viewer.app import main

main()
