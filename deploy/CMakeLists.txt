# deploy: see subdirectories
