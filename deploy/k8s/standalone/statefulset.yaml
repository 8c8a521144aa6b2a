# pto-server without a database: `kubectl apply -f deploy/k8s/standalone/ -f deploy/k8s/service.yaml`
# (deploy/README.md, "Kubernetes without a database"). ONE replica: it keeps scenes and jobs
# itself. For more than one, share a database (../deployment.yaml).
# A StatefulSet rather than a Deployment: every replica keeps its own scene store on its own
# PersistentVolumeClaim (pto-data-pto-server-N, from volumeClaimTemplates below) and has a stable
# name (pto-server-N.pto-server-replicas) by which a client reaches the replica that runs its job.
# One claim shared by the pods of a Deployment would not do: each server loads the directory once
# at start and numbers versions itself (deploy/README.md, "Scaling out").
# The image: push pto-server:dev (deploy/README.md) to a registry the cluster pulls from and put
# its name here, or load it into the nodes (kind load, minikube image load).
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: pto-server
  labels: {app.kubernetes.io/name: pto-server}
spec:
  serviceName: pto-server-replicas
  replicas: 1
  podManagementPolicy: Parallel
  selector:
    matchLabels: {app.kubernetes.io/name: pto-server}
  template:
    metadata:
      labels: {app.kubernetes.io/name: pto-server}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      # Longer than --shutdown-grace (10 s) plus the 5 s streams get for their final message.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: pto-server
          image: pto-server:dev
          imagePullPolicy: IfNotPresent
          # The image's entrypoint and defaults: --listen 0.0.0.0:50051 --data-dir /var/lib/pto
          # --metrics-address 0.0.0.0:9090 (as PTO_* variables).
          env:
            - name: PTO_WORKERS   # planning threads = the CPU limit (the server would count the node's cores)
              valueFrom:
                resourceFieldRef: {resource: limits.cpu, divisor: "1"}
            - name: PTO_MAX_JOB_MEMORY_MB
              value: "768"
            - name: PTO_LOG_FORMAT
              value: json
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9090}
          resources:
            requests: {cpu: "1", memory: 512Mi}
            limits: {cpu: "2", memory: 2Gi}
          # grpc.health.v1.Health: SERVING once started, NOT_SERVING from SIGTERM on, so a
          # stopping replica leaves the Service before its streams end.
          startupProbe:
            grpc: {port: 50051}
            periodSeconds: 2
            failureThreshold: 30
          readinessProbe:
            grpc: {port: 50051}
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            grpc: {port: 50051}
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: pto-data, mountPath: /var/lib/pto}
            - {name: tmp, mountPath: /tmp}
      volumes:
        - name: tmp
          emptyDir: {sizeLimit: 64Mi}
  volumeClaimTemplates:
    - metadata:
        name: pto-data
        labels: {app.kubernetes.io/name: pto-server}
      spec:
        accessModes: [ReadWriteOnce]
        resources:
          requests: {storage: 1Gi}
