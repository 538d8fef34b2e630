<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile for the service servers of rectifier_ros (rmw_fastrtps_cpp, Fast DDS 2.x).

  rmw_fastrtps loads the data_writer profile named "service" for the response writer of every
  service server.  Before it sends an answer, the server waits until its response writer has
  matched the calling client's response reader, for at most that writer's
  reliability.max_blocking_time (Fast DDS default 100 ms); then it drops the answer ("failed to
  send response (timeout): client will not receive response") and the client waits forever.
  The request can arrive before that match whenever discovery is slower than the request: a
  client that calls as soon as it sees the service (`ros2 service call`, a test), on a loaded
  machine.  Here the wait is 2 s.  Only a response whose client has not been matched yet waits,
  and only as long as the match takes; the executor of the server is blocked meanwhile.

  Use: export FASTRTPS_DEFAULT_PROFILES_FILE=<this file> before starting the nodes
  (scripts/env.sh does it for the tests, benchmarks and the demo).  The file sets nothing
  else: transports and discovery stay as ROS configures them.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="service">
    <qos>
      <reliability>
        <kind>RELIABLE</kind>
        <max_blocking_time>
          <sec>2</sec>
          <nanosec>0</nanosec>
        </max_blocking_time>
      </reliability>
    </qos>
  </data_writer>
</profiles>
