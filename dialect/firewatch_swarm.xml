<?xml version="1.0"?>
<!--
  Firewatch swarm messages: what the companions of a Firewatch fleet say to
  each other on the swarm link (MAVLink 2, signed with the fleet key).

  This file holds only the swarm messages and includes nothing, so that the
  Rust side (build.rs, mavlink-bindgen) generates just these; the autopilot
  messages come from the `mavlink` crate's ardupilotmega dialect. Decoders of
  the whole stream (pymavlink, MAVProxy) use firewatch.xml, which includes
  ardupilotmega.xml and this file.

  Id range: messages 44000 - 44099. No published dialect uses it: the
  all.xml of the MAVLink definitions shipped with the `mavlink` 0.21 crate
  allocates ardupilotmega 11000 - 11999, ASLUAV 8000 - 8999, common 300 - 10000
  (plus 12900 - 12920), uAvionix 10001 - 10999, icarous 42000 - 42999,
  cubepilot 50000 - 50099, ras_a 51000 - 51999, csAirLink 52000 - 52099,
  reserved 52100 - 52499, marsh 52500 - 52599, stemstudios 52600 - 52609,
  reserved 53000 - 53999, storm32 60000 - 60049, AVSSUAS 60050 - 60099; and no
  message of any XML in message_definitions/v1.0 has an id in 43000 - 45999
  (the highest below 50000 is icarous' 42001).

  Identities: drone instance i has system id i + 1, leaders first (the leader
  of coalition k is instance k, follower j is instance C + j for C
  coalitions); the companion is component 191 (MAV_COMP_ID_ONBOARD_COMPUTER).
  `leader` fields hold coalition indices and `follower` fields fleet indices
  of followers, as in the negotiation (src/coalition/protocol/messages.rs);
  target_system 0 addresses every follower in radio range. When a leader
  fails, the member that succeeds it speaks for its coalition from its own
  system id, announced by an FW_ROSTER of a higher epoch; `leader` fields
  keep the coalition index.

  Fields are declared in wire order (largest type first, as MAVLink sorts
  them), so the declared order is the order on the wire.
-->
<mavlink>
  <enums>
    <enum name="FW_ROLE">
      <description>What a companion is in the fleet.</description>
      <entry value="0" name="FW_ROLE_LEADER">
        <description>Leads a coalition (a fixed-wing that places the coalition and recruits its members, or the member that succeeded a failed leader and keeps its sector).</description>
      </entry>
      <entry value="1" name="FW_ROLE_FOLLOWER">
        <description>Member of a coalition, or negotiating to become one.</description>
      </entry>
      <entry value="2" name="FW_ROLE_SPARE">
        <description>Follower held back in no coalition: a recruit for replacing a member that fails.</description>
      </entry>
    </enum>
    <enum name="FW_PHASE">
      <description>Where a companion is in the mission.</description>
      <entry value="0" name="FW_PHASE_BOOT">
        <description>Starting: waiting for its autopilot and the mission.</description>
      </entry>
      <entry value="1" name="FW_PHASE_NEGOTIATING">
        <description>Forming coalitions (proposals, bids, assignments).</description>
      </entry>
      <entry value="2" name="FW_PHASE_TRANSIT">
        <description>Flying to its sector point.</description>
      </entry>
      <entry value="3" name="FW_PHASE_ORBITING">
        <description>Orbiting its sector point clockwise.</description>
      </entry>
      <entry value="4" name="FW_PHASE_LOITERING">
        <description>Holding position without a sector (a spare, or a leader over its coalition centre).</description>
      </entry>
      <entry value="5" name="FW_PHASE_RETURNING">
        <description>Returning to launch.</description>
      </entry>
      <entry value="6" name="FW_PHASE_LANDED">
        <description>On the ground, disarmed.</description>
      </entry>
      <entry value="7" name="FW_PHASE_FAILED">
        <description>Out of the mission: autopilot lost, battery exhausted or a fault.</description>
      </entry>
    </enum>
  </enums>
  <messages>
    <message id="44000" name="FW_PROPOSAL">
      <description>A leader's call for members: the needs and the region of its coalition. Leader to the followers in range (target_system 0), or to one follower.</description>
      <field type="float" name="centre_x" units="m">Coalition centre, local east of the mission origin.</field>
      <field type="float" name="centre_y" units="m">Coalition centre, local north of the mission origin.</field>
      <field type="float" name="radius" units="m">Radius of the coalition zone.</field>
      <field type="float" name="mission_time" units="s">Time on station the members must be able to fly.</field>
      <field type="float[8]" name="required_properties">Required properties P_k, dimensionless, compared entry by entry with a follower's properties; unused entries 0.</field>
      <field type="float[8]" name="required_resources">Required extra resources R_k, in each resource's own unit as the mission defines it; unused entries 0.</field>
      <field type="uint16_t" name="leader">Sending leader, coalition index (its system id is leader + 1, or its successor's).</field>
      <field type="uint8_t" name="target_system">Recipient system id, 0 for every follower in range.</field>
      <field type="uint8_t" name="target_component">Recipient component id: 191 (companion), 0 with target_system 0.</field>
      <field type="uint8_t" name="sectors">Number of sectors (places) in the coalition.</field>
      <field type="uint8_t" name="priority" units="%">Region priority: percentage of the coalition zone on fire.</field>
    </message>
    <message id="44001" name="FW_RESPONSE">
      <description>A follower's answer to a proposal: its identity, position, endurance and price. Follower to the leader that proposed, or to every leader (target_system 0, leader 65535).</description>
      <field type="double" name="price" units="m">Current auction price of the follower, in metres of flight (0 in the paper's method).</field>
      <field type="float" name="x" units="m">Follower position, local east of the mission origin.</field>
      <field type="float" name="y" units="m">Follower position, local north of the mission origin.</field>
      <field type="float" name="speed" units="m/s">Cruise speed.</field>
      <field type="float" name="flight_time" units="s">Remaining flight time on the battery.</field>
      <field type="float[8]" name="properties">Properties p of the follower, dimensionless; unused entries 0.</field>
      <field type="float[8]" name="resources">Extra resources r of the follower, in each resource's own unit; unused entries 0.</field>
      <field type="uint16_t" name="follower">Sending follower, fleet index among the followers (its system id is C + follower + 1).</field>
      <field type="uint16_t" name="leader">Leader answered, coalition index; 65535 for every leader.</field>
      <field type="uint8_t" name="target_system">Recipient system id: the leader's (leader + 1, or its successor's); 0 for every leader.</field>
      <field type="uint8_t" name="target_component">Recipient component id: 191 (companion).</field>
    </message>
    <message id="44002" name="FW_BID">
      <description>A leader's request that a follower join its coalition, for a sector, at a price. Leader to follower; answered by FW_ANSWER with the same seq.</description>
      <field type="double" name="amount" units="m">Offered price in metres of flight (auction); 0 in the paper's method.</field>
      <field type="uint16_t" name="leader">Bidding leader, coalition index.</field>
      <field type="uint16_t" name="follower">Target follower, fleet index among the followers.</field>
      <field type="uint16_t" name="seq">Request number, echoed in the answer.</field>
      <field type="uint8_t" name="target_system">Recipient system id: the follower's (C + follower + 1).</field>
      <field type="uint8_t" name="target_component">Recipient component id: 191 (companion).</field>
      <field type="uint8_t" name="sector">Sector index the bid is for.</field>
    </message>
    <message id="44003" name="FW_ANSWER">
      <description>A follower's yes or no to a bid. Follower to the leader that bid.</description>
      <field type="double" name="price" units="m">The follower's price after the request, in metres of flight; +infinity once committed to another coalition.</field>
      <field type="uint16_t" name="follower">Answering follower, fleet index among the followers.</field>
      <field type="uint16_t" name="leader">Leader that bid, coalition index.</field>
      <field type="uint16_t" name="seq">Request number answered (the bid's seq).</field>
      <field type="uint8_t" name="target_system">Recipient system id: the leader's (leader + 1, or its successor's).</field>
      <field type="uint8_t" name="target_component">Recipient component id: 191 (companion).</field>
      <field type="uint8_t" name="accept">1: yes, the follower joins; 0: no.</field>
    </message>
    <message id="44004" name="FW_OUTBID">
      <description>A follower tells a leader that another leader outbid it for the follower. Follower to leader, repeated until FW_OUTBID_ACK.</description>
      <field type="double" name="price" units="m">The follower's new price, in metres of flight.</field>
      <field type="uint16_t" name="follower">The follower, fleet index among the followers.</field>
      <field type="uint16_t" name="leader">The leader that lost it, coalition index.</field>
      <field type="uint16_t" name="seq">The follower's request number, echoed in the acknowledgement.</field>
      <field type="uint8_t" name="target_system">Recipient system id: the leader's (leader + 1, or its successor's).</field>
      <field type="uint8_t" name="target_component">Recipient component id: 191 (companion).</field>
      <field type="uint8_t" name="sector">Sector index the follower held in that coalition.</field>
    </message>
    <message id="44005" name="FW_OUTBID_ACK">
      <description>A leader confirms it heard an FW_OUTBID. Leader to follower.</description>
      <field type="uint16_t" name="leader">The leader, coalition index.</field>
      <field type="uint16_t" name="follower">The follower, fleet index among the followers.</field>
      <field type="uint16_t" name="seq">The follower's request number (the FW_OUTBID's seq).</field>
      <field type="uint8_t" name="target_system">Recipient system id: the follower's (C + follower + 1).</field>
      <field type="uint8_t" name="target_component">Recipient component id: 191 (companion).</field>
    </message>
    <message id="44006" name="FW_ASSIGN">
      <description>A leader's final instruction to a member: fly to this sector point and orbit it clockwise. Leader to follower; answered by FW_ASSIGN_ACK with the same seq.</description>
      <field type="float" name="x" units="m">Sector point, local east of the mission origin.</field>
      <field type="float" name="y" units="m">Sector point, local north of the mission origin.</field>
      <field type="float" name="orbit_radius" units="m">Radius of the clockwise orbit around the sector point.</field>
      <field type="uint16_t" name="leader">The leader, coalition index.</field>
      <field type="uint16_t" name="follower">The member, fleet index among the followers.</field>
      <field type="uint16_t" name="seq">Request number, echoed in the acknowledgement.</field>
      <field type="uint8_t" name="target_system">Recipient system id: the follower's (C + follower + 1).</field>
      <field type="uint8_t" name="target_component">Recipient component id: 191 (companion).</field>
      <field type="uint8_t" name="sector">Sector index assigned.</field>
    </message>
    <message id="44007" name="FW_ASSIGN_ACK">
      <description>A member's confirmation (or refusal) of an assignment. Follower to leader.</description>
      <field type="double" name="price" units="m">The follower's price, in metres of flight.</field>
      <field type="uint16_t" name="follower">The member, fleet index among the followers.</field>
      <field type="uint16_t" name="leader">The leader, coalition index.</field>
      <field type="uint16_t" name="seq">Request number answered (the assignment's seq).</field>
      <field type="uint8_t" name="target_system">Recipient system id: the leader's (leader + 1, or its successor's).</field>
      <field type="uint8_t" name="target_component">Recipient component id: 191 (companion).</field>
      <field type="uint8_t" name="sector">Sector index acknowledged.</field>
      <field type="uint8_t" name="accept">1: the member commits to the sector; 0: it refuses.</field>
    </message>
    <message id="44008" name="FW_STATUS">
      <description>A companion's report of itself, broadcast on the swarm link at about 1 Hz (and mirrored to a ground station).</description>
      <field type="uint32_t" name="time_boot_ms" units="ms">Timestamp (time since the companion booted).</field>
      <field type="int32_t" name="lat" units="degE7">Latitude (WGS84) of the drone.</field>
      <field type="int32_t" name="lon" units="degE7">Longitude (WGS84) of the drone.</field>
      <field type="int32_t" name="relative_alt" units="mm">Altitude above home.</field>
      <field type="int32_t" name="sector_lat" units="degE7">Latitude (WGS84) of the sector point it orbits or flies to; 0 with no sector.</field>
      <field type="int32_t" name="sector_lon" units="degE7">Longitude (WGS84) of the sector point; 0 with no sector.</field>
      <field type="float" name="orbit_radius" units="m">Radius of its clockwise orbit; 0 with no sector.</field>
      <field type="uint16_t" name="battery_remaining" units="s">Flight time left on the battery; UINT16_MAX when unknown.</field>
      <field type="uint8_t" name="role" enum="FW_ROLE">Role in the fleet.</field>
      <field type="uint8_t" name="coalition">Coalition index it leads or belongs to; 255 for none.</field>
      <field type="uint8_t" name="sector">Sector index within the coalition; 255 for none.</field>
      <field type="uint8_t" name="phase" enum="FW_PHASE">Mission phase.</field>
      <field type="uint8_t" name="leader_system">System id of its coalition's leader (its own for a leader); 0 for none.</field>
      <extensions/>
      <field type="int16_t[5]" name="held_east" units="m">Clearance (docs/separation.md): the chain of points of the air space the drone holds, east of its position (lat, lon above). Entries past held_points are 0.</field>
      <field type="int16_t[5]" name="held_north" units="m">North of its position, of each point the drone holds.</field>
      <field type="int16_t[5]" name="held_up" units="dm">Height above home of each point the drone holds.</field>
      <field type="uint16_t[5]" name="held_slack" units="dm">How far the drone may stray horizontally around each point it holds (a leg: the larger of its ends').</field>
      <field type="uint8_t" name="held_hold" units="dm">How far it may stray vertically from the heights of the chain it holds.</field>
      <field type="uint8_t" name="held_points">Points of the chain the drone holds: 0 when it holds none (on the ground), 1 for a hover, up to 5.</field>
      <field type="int16_t[5]" name="pending_east" units="m">The chain of points of the air space the drone asks for (its next move, not yet cleared), east of its position.</field>
      <field type="int16_t[5]" name="pending_north" units="m">North of its position, of each point it asks for.</field>
      <field type="int16_t[5]" name="pending_up" units="dm">Height above home of each point it asks for.</field>
      <field type="uint16_t[5]" name="pending_slack" units="dm">How far it may stray horizontally around each point it asks for.</field>
      <field type="uint8_t" name="pending_hold" units="dm">How far it may stray vertically from the heights of the chain it asks for.</field>
      <field type="uint8_t" name="pending_points">Points of the chain the drone asks for: 0 when it asks for nothing.</field>
    </message>
    <message id="44009" name="FW_ROSTER">
      <description>A leader's list of its members, broadcast to them, so that the member with the longest remaining battery can take over if the leader fails. Entries past `count` are 0.</description>
      <field type="uint32_t" name="epoch">Roster epoch: increases by one with every change of the roster; a member keeps the roster of the highest epoch.</field>
      <field type="uint16_t[16]" name="battery_remaining" units="s">Flight time left on each member's battery, as last reported; UINT16_MAX when unknown.</field>
      <field type="uint8_t[16]" name="members">System id of each member.</field>
      <field type="uint8_t[16]" name="sectors">Sector index of each member; 255 for none.</field>
      <field type="uint8_t" name="coalition">Coalition index of the sending leader.</field>
      <field type="uint8_t" name="count">Number of members listed (at most 16).</field>
    </message>
    <message id="44010" name="FW_PERIMETER">
      <description>One chunk of a fire perimeter (a MultiPolygon with holes, as a mapping flight reports it), from a perimeter publisher (any system id, e.g. an operator's ground station with `firewatch perimeter`) to every drone. A perimeter is cut into chunks of at most 30 vertices, each chunk holding vertices of one ring of one polygon; a ring is the concatenation of its chunks in chunk order, its closing vertex (the first again) not sent. A receiver applies an update once it holds every chunk of it, and only if its number is above the highest it has applied (docs/swarm.md). Entries of lat and lon past vertex_count are 0.</description>
      <field type="uint32_t" name="update">Update number: increases with every perimeter a publisher sends; a receiver keeps the highest it has applied and drops updates not above it.</field>
      <field type="int32_t[30]" name="lat" units="degE7">Latitude (WGS84) of each vertex of this chunk, in ring order.</field>
      <field type="int32_t[30]" name="lon" units="degE7">Longitude (WGS84) of each vertex of this chunk, in ring order.</field>
      <field type="uint16_t" name="total_vertices">Vertices of the whole perimeter (every ring of every polygon, closing vertices not sent), the same in every chunk of the update: the chunks' vertex_count add up to it. At most 4096.</field>
      <field type="uint8_t" name="chunk">Index of this chunk in the update, from 0.</field>
      <field type="uint8_t" name="chunk_count">Chunks in the update (at least 1), the same in every chunk of it: the update is complete when chunks 0 to chunk_count - 1 have arrived.</field>
      <field type="uint8_t" name="polygon">Index of the polygon the vertices belong to, from 0 (a spot fire is a polygon of its own).</field>
      <field type="uint8_t" name="ring">Index of the ring in its polygon: 0 the exterior, 1 and up the holes (unburnt islands).</field>
      <field type="uint8_t" name="vertex_count">Valid vertices in this chunk: 1 to 30.</field>
    </message>
    <message id="44011" name="FW_PERIMETER_ACK">
      <description>A drone's answer to a perimeter publisher (docs/companion.md, "The operator's channel"): which update it holds and, while an update is in progress, which of its chunks it has, so that the publisher resends only what is missing. Sent once when the drone applies an update, then at most every 2 s while chunks of the publisher's keep arriving (of an update in progress, or of one it already holds or has passed). Entries of chunks past the update's chunk count are 0, so an acknowledgement of an update held is 10 bytes of payload.</description>
      <field type="uint32_t" name="update">The update this answers: the update of the chunks heard from the publisher.</field>
      <field type="uint32_t" name="held">The highest update the drone has applied (from any publisher); 0 for none. At or above `update`: the drone holds it (or a newer one).</field>
      <field type="uint8_t" name="target_system">The publisher's system id.</field>
      <field type="uint8_t" name="target_component">The publisher's component id: 190 (MAV_COMP_ID_MISSIONPLANNER).</field>
      <field type="uint8_t[32]" name="chunks">Bit k % 8 of byte k / 8 set: chunk k of `update` is held. All 0 when the update is held whole (`held` at or above `update`) or none of it arrived.</field>
    </message>
  </messages>
</mavlink>
