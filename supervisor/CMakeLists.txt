# supervisor: see subdirectories
