<?xml version="1.0" encoding="UTF-8" ?>
<!-- A Fast DDS participant profile for contexts (participants) that outlive their nodes, as the test
     rigs' do (tests/conftest.py sets FASTRTPS_DEFAULT_PROFILES_FILE to this file unless it is set
     already). One change from Fast DDS 2.14's defaults: a participant announces itself every 0.25 s
     instead of every 3 s. A node made into a participant with no node left matched the others'
     endpoints only at that participant's next announcement in most tries, in one process or two, so
     it waited up to 3 s; with this profile up to about 0.3 s. A participant that kept a node (every
     launched node's) matches at once either way (bench/discovery.py, docs/reliability.md §5). -->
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
