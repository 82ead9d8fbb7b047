<?xml version="1.0" encoding="UTF-8" ?>
<!-- A Fast DDS participant profile for several participants (contexts) in one process, as the test
     rigs have them (tests/conftest.py sets FASTRTPS_DEFAULT_PROFILES_FILE to this file unless it is
     set already). One change from Fast DDS 2.14's defaults: a participant announces itself every
     0.25 s instead of every 3 s. A node made into one of several participants of a process matched
     the others' endpoints only at that participant's next announcement in most tries, so it waited
     up to 3 s; with this profile up to 0.25 s. Participants in separate processes (the launched
     nodes) match at once either way (bench/discovery.py, docs/reliability.md §5). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="hippo_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>250000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
