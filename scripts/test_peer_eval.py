#!/usr/bin/env python3
"""Tests of peer_eval.py's reading of `identify`'s output and of its scoring (stdlib unittest):
    python3 scripts/test_peer_eval.py
The lines below are the formats src/cli/identify.rs prints (`summary`)."""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peer_eval  # noqa: E402

GLR = """identify: f.csv on RotorPy hexarotor (6 rotors): 14001 rows used, 0 skipped, t = 0 .. 14 s
final wrench: tau = (0.000001, 0.000002, 0.000003) N m, thrust = 59.350000 N
decision: glr (the sequential detector on the gyro)
fault: rotor 6 declared at t = 8.793 s, factor = 0.9870
fault: rotor 5 declared at t = 9.625 s, factor = 0.6680
fault: rotor 5 declared at t = 9.9 s, factor = 0.6600
fault factors at the end: [0.9900, 1.0000, 1.0000, 1.0000, 0.6400, 0.9870]
"""
PAPER = """decision line the script ignores
fault: rotor 3 declared at t = 9.14 s (evidence from t = 8.84 s), alpha = 0.4930
fault: rotor 5 declared at t = 11.5 s, alpha = 0.7430
fault factors at the end: [1.0000, 1.0000, 0.4440, 1.0000, 0.7430, 1.0000]
"""
FAULTY = {"name": "X01", "set": "X", "rotor": "5", "alpha": "0.624", "onset": "9.45"}
FREE = {"name": "X02", "set": "X", "rotor": "", "alpha": "", "onset": ""}


class ParseIdentify(unittest.TestCase):
    def test_glr_lines(self):
        d, f = peer_eval.parse_identify(GLR)
        self.assertEqual(d, [((6,), 8.793, 0.987), ((5,), 9.625, 0.668), ((5,), 9.9, 0.66)])
        self.assertEqual(f, [0.99, 1.0, 1.0, 1.0, 0.64, 0.987])

    def test_paper_lines(self):
        d, f = peer_eval.parse_identify(PAPER)
        self.assertEqual(d, [((3,), 9.14, 0.493), ((5,), 11.5, 0.743)])
        self.assertEqual(f[2], 0.444)

    def test_a_declared_pair(self):
        d, _ = peer_eval.parse_identify("fault: rotors 6|8 declared at t = 2.5 s, factor = 0.3\n")
        self.assertEqual(d, [((6, 8), 2.5, 0.3)])

    def test_nothing_declared(self):
        self.assertEqual(peer_eval.parse_identify("fault: none declared\n"), ([], None))

    def test_an_unreadable_declaration_is_an_error(self):
        with self.assertRaises(peer_eval.Unreadable):
            peer_eval.parse_identify("fault: rotor 3 declared at time 2 s\n")


class Score(unittest.TestCase):
    def test_faulty_flight_with_an_earlier_healthy_declaration(self):
        s = peer_eval.score(FAULTY, *peer_eval.parse_identify(GLR))
        self.assertTrue(s["found"])
        self.assertFalse(s["first"])  # rotor 6 came first, before the onset
        self.assertFalse(s["only"])
        self.assertEqual(s["healthy"], [6])
        self.assertEqual(s["early"], 1)
        self.assertEqual(s["n_healthy"], 1)
        self.assertAlmostEqual(s["latency"], 9.625 - 9.45)
        self.assertAlmostEqual(s["err_decl"], abs(0.668 - 0.624))
        self.assertAlmostEqual(s["err_end"], abs(0.64 - 0.624))

    def test_right_rotor_only(self):
        s = peer_eval.score(FAULTY, [((5,), 9.5, 0.6)], [1, 1, 1, 1, 0.61, 1])
        self.assertTrue(s["found"] and s["first"] and s["only"])
        self.assertEqual((s["healthy"], s["early"], s["n_healthy"]), ([], 0, 0))

    def test_right_rotor_declared_before_the_onset_is_not_found(self):
        s = peer_eval.score(FAULTY, [((5,), 9.0, 0.6)], [1, 1, 1, 1, 0.6, 1])
        self.assertFalse(s["found"] or s["first"] or s["only"])
        self.assertEqual(s["early"], 1)
        self.assertNotIn("latency", s)

    def test_wrong_rotor_only(self):
        s = peer_eval.score(FAULTY, [((2,), 9.5, 0.6)], [1, 0.6, 1, 1, 1, 1])
        self.assertFalse(s["found"] or s["first"] or s["only"])
        self.assertEqual(s["healthy"], [2])
        self.assertNotIn("err_end", s)

    def test_fault_free(self):
        self.assertTrue(peer_eval.score(FREE, [], None)["quiet"])
        s = peer_eval.score(FREE, [((3,), 4.0, 0.99)], [1, 1, 0.99, 1, 1, 1])
        self.assertFalse(s["quiet"])
        self.assertEqual((s["healthy"], s["n_healthy"]), ([3], 1))

    def test_percentile_is_nearest_rank(self):
        self.assertEqual(peer_eval.percentile([0.1, 0.2, 0.3, 0.4], 95), 0.4)
        self.assertEqual(peer_eval.percentile([0.1, 0.2, 0.3, 0.4], 50), 0.2)
        self.assertEqual(peer_eval.percentile(list(range(1, 21)), 95), 19)


if __name__ == "__main__":
    unittest.main()
