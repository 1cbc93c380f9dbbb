# plant: see subdirectories
