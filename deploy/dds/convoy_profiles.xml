<?xml version="1.0" encoding="UTF-8" ?>
<!--
  convoy DDS QoS profiles (Fast DDS 2.9 XML syntax).

  Loaded by convoy::dds::Participant (DomainParticipantFactory::load_XML_profiles_file) and
  selected by profile name; the names are constants in idl/dds/include/convoy/dds/topics.hpp.
  tests/dds checks that this file loads and that every profile yields the QoS described here.

  Participant profiles (one per deployment situation):
    convoy_default                   SIMPLE discovery, built-in transports (SHM + UDPv4).
                                     Single host or a wired LAN with working multicast.
    convoy_udp_only                  SIMPLE discovery, UDPv4 only. For network-namespace
                                     tests: the SHM transport crosses namespaces (they share
                                     /dev/shm) and would bypass the simulated network.
    convoy_discovery_client          CLIENT of a discovery server at 127.0.0.1:11811 (server
                                     id 0: `fast-discovery-server -i 0`), built-in transports.
                                     Needed for large convoys (SIMPLE discovery of ~100
                                     participants on one host does not converge) and Wi-Fi.
    convoy_discovery_client_udp_only The same over UDPv4 only (distributed tests with a server).
  Alternative to the client profiles: use convoy_default (or convoy_udp_only) and set
  ROS_DISCOVERY_SERVER=<ip>:<port>[;<ip>:<port>...]; Fast DDS then turns a SIMPLE participant
  into a client of those servers (server id = position in the list).
  mutation_tries 400 (every participant profile): Fast DDS 2.9 gives every participant process the same first
  port and tries the next one up to mutation_tries times, 100 by default, which capped a host
  at ~101 participants per domain (a 100-robot launch has 104; its last agents never matched).
  With unicast-only initial peers, maxInitialPeersRange must cover the participants per host.
  send_buffers (every participant profile): 2 preallocated, more allocated when a send finds none
  free. The default preallocates one 64 KB buffer per thread that may send, 12 in an agent, most
  never used: 2 here took 0.4-0.7 MB off each agent's peak RSS (tests/bench, part 6).

  Endpoint profiles (the Fast DDS 2.9 XML has no inheritance, so each role is spelled out):
    convoy_control_writer / _reader  pose stream, plant status, wheel torques:
                                     best effort, volatile, keep-last 1 per robot. A lost
                                     sample is superseded by the next tick; the plant counts a
                                     missing answer as a deadline miss and holds the torque.
    convoy_pose_frame_writer / _reader  the plant's pose frames (every robot's pose of a tick):
                                     best effort, volatile; the reader keeps the newest frame
                                     (one allocated up front), the writer the last 4.
    convoy_answers_writer / _reader  the plant's forwarded answers to the recorder: reliable,
                                     transient-local, keep-last 64 batches, heartbeat 20 ms.
    convoy_ros2_mirror_writer        the plant's ROS 2-visible mirrors (dds.ros2_names:
                                     rt/convoy/robot_N/pose, /reference): reliable, volatile,
                                     keep-last 1 (matches ROS 2's default and sensor-data QoS).
    convoy_assignment_writer / _reader  reliable, transient-local, keep-last 1 per robot: a
                                     late or restarted agent receives its current assignment.
                                     EXCLUSIVE ownership: of the supervisors (a primary and a
                                     standby one), readers take each robot's assignment from
                                     the alive writer of highest strength (set in code:
                                     primary 100, standby 50). Writer and reader MANUAL_BY_TOPIC
                                     liveliness with a 500 ms lease (the supervisor asserts it
                                     every 20 ms): a dead primary's writer loses
                                     liveliness, so its ownership, within 500 ms, where the
                                     participant lease (20 s) would keep a killed one the owner.
                                     (A reader requesting the default AUTOMATIC/infinite lease
                                     does not track the writer's: measured, no hand-over in 5 s.)
                                     Heartbeat period 100 ms: with the MANUAL_BY_TOPIC writer a
                                     late reader (a restarted agent, convoy ctl) got its
                                     transient-local samples only at the next heartbeat, 3.4 s
                                     with the 3 s default; 0.5 s with 100 ms.
    convoy_record_summary_writer / _reader  the recorder's RecordSummary: reliable,
                                     transient-local, keep-last 1, shared ownership (one writer).
    convoy_status_writer / _reader   reliable, keep-last 4 per robot, MANUAL_BY_TOPIC
                                     liveliness with a 500 ms lease (the agent calls
                                     assert_liveliness, at least every ~150 ms, writing a
                                     sample also asserts it) and a 1 s deadline per robot.
                                     Reliable because Fast DDS sends the manual liveliness
                                     assertion as a heartbeat, which only reliable writers send.
                                     AUTOMATIC liveliness does not detect one lost writer among
                                     live ones in Fast DDS 2.9.1; MANUAL_BY_TOPIC does.
    convoy_command_writer / _reader  reliable, volatile, keep-last 32 (Command is not keyed,
                                     so the depth covers a burst of commands).
  Resource limits: writers max_instances 0 (unlimited; the Fast DDS default is 10 instances,
  too few for a convoy of more than 10 robots on one keyed topic). Keyed readers 1024 (the
  scenario's robot limit, MAX_RECORDED_ROBOTS): a flood of made-up robot ids cannot grow their
  history without bound; when it is full, Fast DDS makes room by dropping an instance with no
  sample held, which every convoy reader's is (it takes each sample at once).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>convoy_udpv4</transport_id>
        <type>UDPv4</type>
        <!-- Initial peers without a port (convoy_initial_peers, written by a secured launch
             across hosts) are announced to the well-known ports of this many participants per
             host: the base station runs five or more (the Fast DDS default is 4). -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <!-- ======================== participant profiles ======================== -->

    <!-- Default: SIMPLE discovery (multicast), built-in SHM + UDPv4 transports. -->
    <participant profile_name="convoy_default">
      <rtps>
        <name>convoy</name>
        <allocation>
          <send_buffers>
            <preallocated_number>2</preallocated_number>
            <dynamic>true</dynamic>
          </send_buffers>
        </allocation>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
          </discovery_config>
          <mutation_tries>400</mutation_tries>
        </builtin>
      </rtps>
    </participant>

    <!-- UDPv4 only (no SHM): for network-namespace and other distributed tests. -->
    <participant profile_name="convoy_udp_only">
      <rtps>
        <name>convoy</name>
        <allocation>
          <send_buffers>
            <preallocated_number>2</preallocated_number>
            <dynamic>true</dynamic>
          </send_buffers>
        </allocation>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
          </discovery_config>
          <mutation_tries>400</mutation_tries>
        </builtin>
        <userTransports>
          <transport_id>convoy_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Discovery-server client: server id 0 (GUID prefix 44.53.00.5f.45.50.52.4f.53.49.4d.41)
         at 127.0.0.1:11811, the defaults of `fast-discovery-server -i 0`. Edit the address
         (or use ROS_DISCOVERY_SERVER with convoy_default) for a remote server. -->
    <participant profile_name="convoy_discovery_client">
      <rtps>
        <name>convoy</name>
        <allocation>
          <send_buffers>
            <preallocated_number>2</preallocated_number>
            <dynamic>true</dynamic>
          </send_buffers>
        </allocation>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
          </discovery_config>
          <mutation_tries>400</mutation_tries>
        </builtin>
      </rtps>
    </participant>

    <!-- Discovery-server client over UDPv4 only (distributed tests with a server). -->
    <participant profile_name="convoy_discovery_client_udp_only">
      <rtps>
        <name>convoy</name>
        <allocation>
          <send_buffers>
            <preallocated_number>2</preallocated_number>
            <dynamic>true</dynamic>
          </send_buffers>
        </allocation>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
          </discovery_config>
          <mutation_tries>400</mutation_tries>
        </builtin>
        <userTransports>
          <transport_id>convoy_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- ======================== control streams: pose, torques ======================== -->

    <!-- Best effort, volatile, keep-last 1 per robot; synchronous publish (sent in write()). -->
    <data_writer profile_name="convoy_control_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <publishMode>
          <kind>SYNCHRONOUS</kind>
        </publishMode>
      </qos>
    </data_writer>

    <data_reader profile_name="convoy_control_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
    </data_reader>

    <!-- The plant's pose frames (plant -> agents, msg::PoseFrame, one tick's poses of up to 256
         robots, about 20 KB at most): best effort, volatile, like the control profiles. The
         reader keeps the newest frame, with room for one allocated up front instead of Fast
         DDS's default 100 (a pool of frames of the largest size took 2 MB of every agent's
         heap). The writer keeps the last 4: on one host Fast DDS delivers the frames by data
         sharing, where a reader reads the frame in the writer's pool, and a frame whose slot the
         writer reused before a slow reader got to it is lost to that reader. 4 frames cover a
         tick of 1024 robots (4 frames) or a few ticks with the real-time plant's re-sends. -->
    <data_writer profile_name="convoy_pose_frame_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>4</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>4</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <publishMode>
          <kind>SYNCHRONOUS</kind>
        </publishMode>
      </qos>
    </data_writer>

    <data_reader profile_name="convoy_pose_frame_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>1</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
    </data_reader>

    <!-- Wheel torques (agent -> plant, and a robot's convoy-driver) use the control profiles
         above: best effort, keep-last 1 per robot, sent once, never repaired, nothing waits
         for them. The run record does not read them again from every agent: the plant
         forwards what it received (convoy/answers below).

         The plant's forwarded answers (plant -> recorder, msg::AnswerBatch, about 20 ms of
         answers per batch): reliable, transient-local, keep-last 64 batches (about 1.3 s),
         heartbeat 20 ms; synchronous publish. Reliable so that the record is complete: a batch
         the recorder's receive thread missed (a descheduled recorder under load) is repaired
         within a heartbeat; transient-local so that batches written before the writer matched
         the recorder (the plant waits for that match before tick 0) are not lost. Keep-last
         never blocks the plant: a recorder more than 64 batches behind loses the oldest (its
         ticks become gaps in the record). Until answers were forwarded, every agent's torques
         went reliable to the recorder too: in lockstep that cost 15-35 % of the ticks/s. -->
    <data_writer profile_name="convoy_answers_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>64</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <publishMode>
          <kind>SYNCHRONOUS</kind>
        </publishMode>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>20000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>

    <data_writer profile_name="convoy_ros2_mirror_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <publishMode>
          <kind>SYNCHRONOUS</kind>
        </publishMode>
      </qos>
    </data_writer>

    <data_reader profile_name="convoy_answers_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>64</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
    </data_reader>

    <!-- ======================== assignments ======================== -->

    <!-- Reliable, transient-local, keep-last 1 per robot: late joiners get the current one. -->
    <data_writer profile_name="convoy_assignment_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <ownership>
          <kind>EXCLUSIVE</kind>
        </ownership>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </lease_duration>
        </liveliness>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>

    <data_reader profile_name="convoy_assignment_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <ownership>
          <kind>EXCLUSIVE</kind>
        </ownership>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </lease_duration>
        </liveliness>
      </qos>
    </data_reader>

    <!-- ======================== record summary ======================== -->

    <!-- The recorder's RecordSummary (not keyed): reliable, transient-local, keep-last 1, shared
         ownership: what the assignment profiles were before they became exclusive. -->
    <data_writer profile_name="convoy_record_summary_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
    </data_writer>

    <data_reader profile_name="convoy_record_summary_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
    </data_reader>

    <!-- ======================== run events ======================== -->

    <!-- Reliable, transient-local, keep-last 4096 (not keyed, so one history for all events):
         the plant, which writes the run's summary, receives every event even if it joins late.
         Heartbeat period 100 ms: a reader that matched the writer after its sample went out
         (discovery is not symmetric) gets it at the next heartbeat; with the 3 s default, the
         io_error event of a recorder that fails at once and exits after waiting 3 s for its
         acknowledgement was lost about 1 run in 5 under ctest -j2. Data sharing off: events
         are rare, and its shared-memory pool of 4096 events took 2.3 MB of every process's
         resident memory (a third of an agent's own). -->
    <data_writer profile_name="convoy_event_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>4096</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4096</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
        <data_sharing>
          <kind>OFF</kind>
        </data_sharing>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>

    <data_reader profile_name="convoy_event_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>4096</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4096</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
    </data_reader>

    <!-- ======================== agent status ======================== -->

    <!-- Reliable, keep-last 4 per robot; MANUAL_BY_TOPIC liveliness, lease 500 ms (asserted by
         the agent); offered deadline 1 s per robot. -->
    <data_writer profile_name="convoy_status_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>4</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </lease_duration>
        </liveliness>
        <deadline>
          <period>
            <sec>1</sec>
            <nanosec>0</nanosec>
          </period>
        </deadline>
      </qos>
    </data_writer>

    <!-- Requests MANUAL_BY_TOPIC with the same 500 ms lease and 1 s deadline: losing liveliness
         of one writer, or no status of one robot for 1 s, is reported for that writer/robot. -->
    <data_reader profile_name="convoy_status_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>4</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </lease_duration>
        </liveliness>
        <deadline>
          <period>
            <sec>1</sec>
            <nanosec>0</nanosec>
          </period>
        </deadline>
      </qos>
    </data_reader>

    <!-- ======================== commands (convoy ctl) ======================== -->

    <!-- Reliable, volatile, keep-last 32 (not keyed). `convoy ctl` waits for a match first. -->
    <data_writer profile_name="convoy_command_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>32</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
    </data_writer>

    <data_reader profile_name="convoy_command_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>32</depth>
        </historyQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
    </data_reader>
  </profiles>
</dds>
