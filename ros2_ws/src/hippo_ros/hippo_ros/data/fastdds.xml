<?xml version="1.0" encoding="UTF-8" ?>
<!-- The suite's Fast DDS profile. Every process of the suite takes it (hippo_ros.common.use_dds_profile:
     run_node, the recorder, the param tool, tests/conftest.py, the test harness) unless
     FASTRTPS_DEFAULT_PROFILES_FILE names a profile of one's own. Three changes from Fast DDS 2.14's
     defaults (docs/reliability.md §5 and §6, measured by bench/discovery.py and bench/ros_rtf.py):
     * Writers send no piggyback heartbeat. A writer whose history is full (the suite's publishers keep
       their last 100 messages, so from the 100th on) sent one with every message, and every reader
       answered each with an ACKNACK (a timed event of its own, one more shared-memory message back).
       The periodic heartbeat comes every 0.1 s instead of every 3 s, so a reader still learns of a
       lost sample within 0.1 s, and a writer's wait_for_all_acked (the simulator's at the end of a
       run) returns within about 0.1 s.
     * A writer suppresses a reader's NACK of a sample for 10 ms after sending it (Fast DDS: 0). With 0
       the suppression timer of every reader fired at once after every message, waking the event
       thread each time. 10 ms is one control period at 100 Hz and a tenth of the heartbeat period; a
       reader NACKs in answer to a heartbeat, so a lost sample is still resent after the next one.
     * A participant announces itself every 0.25 s instead of every 3 s. A node made into a participant
       with no node left (the test rigs' contexts, kept between runs) matched the others' endpoints only
       at that participant's next announcement in most tries, so it waited up to 3 s; with this profile
       up to about 0.3 s. A participant that kept a node matches at once either way. -->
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
  <data_writer profile_name="hippo_writer" is_default_profile="true">
    <qos>
      <disable_heartbeat_piggyback>true</disable_heartbeat_piggyback>
    </qos>
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
      <nackSupressionDuration>
        <sec>0</sec>
        <nanosec>10000000</nanosec>
      </nackSupressionDuration>
    </times>
  </data_writer>
</profiles>
