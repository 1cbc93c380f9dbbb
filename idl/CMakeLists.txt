# idl: the contract between the processes and with their files. domain/: the plain structs
# and enums everything shares; scenario/: the scenario schema and its loader; record/: the run
# record format; dds/: the DDS types, topics and the typed edge; convert/: every conversion
# between wire messages, record messages and domain structs.
add_subdirectory(domain)
add_subdirectory(scenario)
add_subdirectory(record)
add_subdirectory(dds)
add_subdirectory(convert)
