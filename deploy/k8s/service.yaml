# pto-server: the address clients use (gRPC on 50051, Prometheus metrics on 9090). Kubernetes
# balances connections, not calls: a gRPC client keeps one connection, so all of its calls reach
# one pod. Spread calls with client-side balancing over pto-server-replicas (below) or a
# gRPC-aware proxy (Envoy, Linkerd, Istio).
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
# pto-server-replicas: headless, one DNS record per ready replica. A client balances its calls over
# them with the target dns:///pto-server-replicas:50051 and the round_robin policy
# (`pto --server dns:///pto-server-replicas:50051 --load-balancing round_robin`, or
# ConnectionOptions::load_balancing in pto::client). Replicas sharing the database answer any
# call, so no call needs to reach a particular one.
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
