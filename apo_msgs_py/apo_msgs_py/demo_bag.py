"""The project's recorder of generated demonstrations: a Demo (apo_cspace.synth) -> pose bag.

A pose bag holds what the tracker would publish, clearly named: ``scene`` (latched scene
JSON), ``logged/<part>/pose`` (the demo's observed poses), ``ground_truth/<part>/pose`` and
``ground_truth/contacts`` (true poses and reduced contact sets, apo.contact_set/1), and
``demo/end`` (std_msgs/Header stamped with the last observation's time) one frame interval
after it. Header stamps and log times are the demonstration time t (seconds from its start).
"""

from rclpy.serialization import serialize_message

from apo_msgs_py import bag as bagio
from apo_msgs_py import convert as cv
from apo_msgs_py import topics


def _abs(topic):
    return bagio.qualified(topic.name)


def demo_records(demo):
    """(topic, type, t_ns, CDR bytes) records of a Demo, in time order."""
    from std_msgs.msg import Header

    part = demo.scene.moving.name
    t = [float(v) for v in demo.t]
    ns = [cv.stamp_ns(cv.stamp_to_msg(v)) for v in t]
    logged, truth = topics.logged_pose(part), topics.ground_truth_pose(part)
    out = [(_abs(topics.SCENE), topics.SCENE.type, ns[0], serialize_message(cv.json_to_msg(demo.scene.to_json())))]
    for i, ti in enumerate(t):
        out.append((_abs(logged), logged.type, ns[i], serialize_message(cv.pose_stamped_to_msg(ti, demo.observed[i]))))
        out.append((_abs(truth), truth.type, ns[i], serialize_message(cv.pose_stamped_to_msg(ti, demo.true_poses[i]))))
        gt = cv.contact_set_to_msg(ti, i, demo.true_poses[i], demo.true_contacts[i], part=part)
        out.append((_abs(topics.GROUND_TRUTH_CONTACTS), topics.GROUND_TRUTH_CONTACTS.type, ns[i], serialize_message(gt)))
    dt = (t[-1] - t[0]) / max(1, len(t) - 1)
    end_ns = cv.stamp_ns(cv.stamp_to_msg(t[-1] + dt))
    end = Header(stamp=cv.stamp_to_msg(t[-1]), frame_id=topics.WORLD_FRAME)
    out.append((_abs(topics.DEMO_END), topics.DEMO_END.type, end_ns, serialize_message(end)))
    return out


def write_demo_bag(path, demo, description, overwrite=False):
    """Write the pose bag of ``demo``; ``description`` (how it was generated) goes into custom_data."""
    custom = {"apo.content": "generated demonstration: logged observed poses + ground truth",
              "apo.generator": description, "apo.mapping": cv.CONTACT_SET_V,
              "apo.frames": str(len(demo.t))}
    return bagio.write_bag(path, demo_records(demo), custom_data=custom, overwrite=overwrite)
