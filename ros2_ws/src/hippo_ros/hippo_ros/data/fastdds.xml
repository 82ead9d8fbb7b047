<?xml version="1.0" encoding="UTF-8" ?>
<!-- The Fast DDS participant profile of the hippo processes (scripts/env.sh sets
     FASTRTPS_DEFAULT_PROFILES_FILE to this file unless it is set already). One change from Fast DDS
     2.14's defaults: a participant announces itself every 0.25 s instead of every 3 s. Here a new
     node's endpoints in a participant that was already discovered match the remote ones only at
     one of those announcements in about a third of tries, so a node made into a running system
     waited up to 3 s for its first message; with 0.25 s, up to 0.25 s (docs/reliability.md §5). -->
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
