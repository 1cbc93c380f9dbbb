# agents: see subdirectories
