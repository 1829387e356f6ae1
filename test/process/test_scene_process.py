"""The arm's scene in a recorded bag, read as Foxglove reads it (issue 12): the launched graph
with ``scene:=true`` and a scripted collision, recorded with ``launch --record``; the bag opened
by our reader and by Foxglove's own TypeScript readers from npm (``@mcap/core``,
``@foxglove/rosmsg``, ``@foxglove/rosmsg2-serialization``), run by node."""

import json
import subprocess

import pytest
from rclpy.serialization import deserialize_message
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from conftest import ROOT, tactile_arm_cmd
from tactile_arm.bag import BagReader

pytestmark = pytest.mark.process
READER = ROOT / 'test' / 'js' / 'read_bag.mjs'


def test_the_recorded_scene_has_the_arm_and_the_contact_arrow_and_foxglove_reads_it(
        procs, tmp_path):
    out = tmp_path / 'run'
    launch = procs.start(tactile_arm_cmd() + ['launch', 'ur5e_taclink', 'scene:=true',
                                              'teleop:=true', '--record', str(out),
                                              '--duration', '12'], name='launch')
    assert launch.wait(timeout=120) == 0, procs.log(launch)
    reader = BagReader(out)
    arrays = [deserialize_message(m.data, MarkerArray)
              for m in reader.messages(['/scene/markers'])]
    assert len(arrays) > 40, len(arrays)                   # 20 Hz over the run
    links = [sum(1 for m in a.markers if m.ns == 'links') for a in arrays]
    assert min(links) > 10 and len(set(links)) == 1        # the arm, the link, the gauge
    assert all(m.header.frame_id == 'world' for a in arrays for m in a.markers)
    skin = [m for a in arrays for m in a.markers if m.ns == 'taclink_skin']
    assert skin and len(skin[-1].points) == len(skin[-1].colors) > 100
    # the estimated contact arrow appears in the collision and goes away after the reaction
    estimate = [next(m for m in a.markers if m.ns == 'contact_estimate') for a in arrays]
    actions = [m.action for m in estimate]
    first_add = actions.index(Marker.ADD)
    assert Marker.DELETE in actions[first_add:], actions
    assert len(estimate[first_add].points) == 2
    # the pressed skin is red somewhere during the collision
    assert min(c.g for m in skin for c in m.colors) < 0.8
    descriptions = [deserialize_message(m.data, String).data
                    for m in reader.messages(['/robot_description'])]
    assert len(descriptions) == 1 and '<mujoco model="ur5e_taclink">' in descriptions[0]

    mcap = next(out.glob('*.mcap'))
    run = subprocess.run(['node', str(READER), str(mcap)], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    seen = json.loads(run.stdout)
    ours = {topic: count for topic, (_, count) in reader.info().topic_counts().items()}
    for topic, count in ours.items():
        assert seen['topics'][topic]['messages'] == count, topic
    markers = seen['markers']
    print(f'Foxglove\'s readers: {len(seen["topics"])} topics, {sum(ours.values())} messages; '
          f'{markers["arrays"]} marker arrays, namespaces {markers["namespaces"]}, '
          f'{markers["contact_adds"]} contact arrows drawn, {markers["contact_deletes"]} deleted')
    assert markers['arrays'] == len(arrays)
    assert markers['links_max'] == links[0] and markers['skin_points_max'] > 100
    assert markers['contact_adds'] == actions.count(Marker.ADD)
    assert markers['contact_deletes'] == actions.count(Marker.DELETE)
    assert list(markers['frames']) == ['world']
    assert seen['robot_description']['messages'] == 1
    assert '<mujoco model="ur5e_taclink">' in seen['robot_description']['starts_with']
    # the Foxglove layout shipped for these bags names only topics the bag has
    layout = json.loads((ROOT / 'config' / 'foxglove_layout.json').read_text())
    named = set()
    for config in layout['configById'].values():
        named |= set(config.get('topics', {}))
        if 'imageMode' in config:
            named.add(config['imageMode']['imageTopic'])
        if 'topicPath' in config:
            named.add(config['topicPath'])
        for path in config.get('paths', []):
            named.add(path['value'].split('.')[0])
    assert named and named <= set(ours), named - set(ours)
