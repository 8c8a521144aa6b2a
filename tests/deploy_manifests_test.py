#!/usr/bin/python3
"""Checks deploy/'s Kubernetes manifests and compose files against each other and pto-server.

No cluster runs here, so this checks what would otherwise only fail at `kubectl apply` or at a
pod's start: every file parses; every Secret key, Service selector and port name, autoscaler
target and compose dependency refers to something that exists; every PTO_* variable is a flag
pto-server knows (its --help lists "[env PTO_...]"); and a replica given PTO_DATABASE_URL clears
the image's PTO_DATA_DIR (pto-server refuses both).

usage: deploy_manifests_test.py SOURCE_DIR PTO_SERVER_BINARY
"""
import glob
import os
import re
import subprocess
import sys
import unittest

import yaml

SOURCE, SERVER = sys.argv[1], sys.argv[2]
DEPLOY = os.path.join(SOURCE, "deploy")


def k8s_documents():
    docs = []
    for path in sorted(glob.glob(os.path.join(DEPLOY, "k8s", "**", "*.yaml"), recursive=True)):
        with open(path) as f:
            for doc in yaml.safe_load_all(f):
                if doc:
                    docs.append((os.path.relpath(path, DEPLOY), doc))
    return docs


def workloads(docs):
    return [(p, d) for p, d in docs if d["kind"] in ("Deployment", "StatefulSet")]


def containers(workload):
    return workload["spec"]["template"]["spec"]["containers"]


def server_env_names():
    text = subprocess.run([SERVER, "--help"], capture_output=True, text=True).stdout
    return set(re.findall(r"\[env (PTO_[A-Z0-9_]+)\]", text))


def env_of(container):
    return {e["name"]: e for e in container.get("env", [])}


class Kubernetes(unittest.TestCase):
    def setUp(self):
        self.docs = k8s_documents()
        self.assertTrue(workloads(self.docs), "no workload in deploy/k8s")

    def test_secret_references_exist(self):
        secrets = {d["metadata"]["name"]: set(d.get("stringData", {})) | set(d.get("data", {}))
                   for _, d in self.docs if d["kind"] == "Secret"}
        for path, w in workloads(self.docs):
            for c in containers(w):
                for e in c.get("env", []):
                    ref = e.get("valueFrom", {}).get("secretKeyRef")
                    if ref:
                        self.assertIn(ref["name"], secrets, f"{path}: {e['name']}")
                        self.assertIn(ref["key"], secrets[ref["name"]], f"{path}: {e['name']}")

    def test_services_select_pods_and_their_ports(self):
        for path, s in [(p, d) for p, d in self.docs if d["kind"] == "Service"]:
            selector = s["spec"]["selector"]
            matched = [w for _, w in workloads(self.docs)
                       if selector.items() <= w["spec"]["template"]["metadata"]["labels"].items()]
            self.assertTrue(matched, f"{path}: {s['metadata']['name']} selects no pods")
            names = {p["name"] for w in matched for c in containers(w) for p in c.get("ports", [])}
            for port in s["spec"]["ports"]:
                if isinstance(port.get("targetPort"), str):
                    self.assertIn(port["targetPort"], names, f"{path}: {s['metadata']['name']}")

    def test_the_autoscaler_targets_a_workload(self):
        kinds = {(d["kind"], d["metadata"]["name"]) for _, d in workloads(self.docs)
                 if not _.startswith("k8s/standalone")}
        for path, h in [(p, d) for p, d in self.docs if d["kind"] == "HorizontalPodAutoscaler"]:
            ref = h["spec"]["scaleTargetRef"]
            self.assertIn((ref["kind"], ref["name"]), kinds, path)

    def test_server_variables_are_flags_and_the_database_clears_the_data_dir(self):
        known = server_env_names()
        self.assertIn("PTO_DATABASE_URL", known)
        for path, w in workloads(self.docs):
            for c in containers(w):
                if c["name"] != "pto-server":
                    continue
                env = env_of(c)
                for name in env:
                    self.assertIn(name, known, f"{path}: {name} is not a pto-server variable")
                if "PTO_DATABASE_URL" in env:
                    self.assertEqual(env.get("PTO_DATA_DIR", {}).get("value"), "", path)
                    self.assertEqual(w["kind"], "Deployment", f"{path}: shared store, no claims")
                    self.assertNotIn("volumeClaimTemplates", w["spec"], path)


class Compose(unittest.TestCase):
    def check(self, name):
        with open(os.path.join(DEPLOY, name)) as f:
            compose = yaml.safe_load(f)
        services = compose["services"]
        known = server_env_names()
        for service_name, s in services.items():
            for dependency in s.get("depends_on", {}):
                self.assertIn(dependency, services, f"{name}: {service_name}")
            env = s.get("environment", {})
            if s.get("image", "").startswith("localhost/pto-server"):
                for variable in env:
                    self.assertIn(variable, known | {"PTO_SERVER"}, f"{name}: {service_name}")
            if "PTO_DATABASE_URL" in env:
                self.assertEqual(env.get("PTO_DATA_DIR"), "", f"{name}: {service_name}")
                host = re.match(r"postgresql://[^@]*@([^:/]+)", env["PTO_DATABASE_URL"]).group(1)
                self.assertIn(host, services, f"{name}: {service_name}'s database")
            for target in re.findall(r"--server\s+\"?([A-Za-z0-9_.-]+):\d+", str(s.get("command"))):
                self.assertIn(target, services, f"{name}: {service_name} calls {target}")
        return services

    def test_two_replicas_share_one_database(self):
        services = self.check("compose.yaml")
        replicas = [n for n, s in services.items() if "PTO_DATABASE_URL" in s.get("environment", {})]
        self.assertGreaterEqual(len(replicas), 2)
        urls = {services[n]["environment"]["PTO_DATABASE_URL"] for n in replicas}
        self.assertEqual(len(urls), 1, "every replica on the same database")

    def test_the_standalone_file(self):
        self.check("compose.standalone.yaml")


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
