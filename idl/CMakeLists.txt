# idl: see subdirectories
