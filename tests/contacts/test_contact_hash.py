"""Contact's kept hash: equal contacts hash alike, also after a pickle to another process."""

import os
import pickle
import subprocess
import sys

from apo_contacts.contacts import Contact

CHECK = """
import pickle, sys
from apo_contacts.contacts import Contact
c = pickle.loads(sys.stdin.buffer.read())
print({Contact("ve", "peg/v0", "left/e2"): "found"}.get(c, "missing"))
"""


def test_hash_survives_a_pickle_to_a_process_with_other_string_hashes():
    c = Contact("ve", "peg/v0", "left/e2")
    assert hash(c) == hash(Contact("ve", "peg/v0", "left/e2")) and {c} == {Contact("ve", "peg/v0", "left/e2")}
    env = dict(os.environ, PYTHONHASHSEED="12345")
    out = subprocess.run([sys.executable, "-c", CHECK], input=pickle.dumps(c), capture_output=True, env=env, check=True)
    assert out.stdout.decode().strip() == "found"
