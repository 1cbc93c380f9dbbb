<?xml version="1.0" encoding="UTF-8" ?>
<!-- Test helper: turns off Fast DDS intraprocess delivery, so that two participants of one test
     process talk over the real transports (SHM / UDP), as separate processes would. Loaded via
     FASTRTPS_DEFAULT_PROFILES_FILE by the *OverTransport ctest entries. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <library_settings>
    <intraprocess_delivery>OFF</intraprocess_delivery>
  </library_settings>
</dds>
