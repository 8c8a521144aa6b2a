# pto-server: the address clients use (gRPC on 50051, Prometheus metrics on 9090). Kubernetes
# balances connections, not calls: a gRPC client keeps one connection, so spread calls with a
# gRPC-aware proxy (Envoy, Linkerd, Istio) or client-side balancing over pto-server-replicas.
apiVersion: v1
kind: Service
metadata:
  name: pto-server
  labels: {app.kubernetes.io/name: pto-server}
spec:
  selector: {app.kubernetes.io/name: pto-server}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, appProtocol: kubernetes.io/h2c}
    - {name: metrics, port: 9090, targetPort: metrics, appProtocol: http}
---
# pto-server-replicas: headless, one DNS record per ready replica. The StatefulSet's pods are
# pto-server-N.pto-server-replicas (for WatchJob/GetJob on the replica that runs a job), and
# dns:///pto-server-replicas:50051 with the round_robin policy balances a gRPC client's calls.
apiVersion: v1
kind: Service
metadata:
  name: pto-server-replicas
  labels: {app.kubernetes.io/name: pto-server}
spec:
  clusterIP: None
  selector: {app.kubernetes.io/name: pto-server}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, appProtocol: kubernetes.io/h2c}
