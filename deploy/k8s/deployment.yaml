# pto-server on Kubernetes: `kubectl apply -f deploy/k8s/` (this file, database.yaml,
# database-secret.yaml, service.yaml, hpa.yaml; deploy/README.md, "Kubernetes").
# A Deployment: the replicas keep no state of their own. Scenes, their versions and the jobs are
# rows in the PostgreSQL of database.yaml (PTO_DATABASE_URL from the pto-database Secret), so any
# replica answers any call, a replica that dies has its jobs taken over by another, and pods are
# interchangeable (no claims, no stable names). Without a database, deploy
# standalone/statefulset.yaml instead: one replica with its own claim.
# The image: push pto-server:dev (deploy/README.md) to a registry the cluster pulls from and put
# its name here, or load it into the nodes (kind load, minikube image load).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: pto-server
  labels: {app.kubernetes.io/name: pto-server}
spec:
  replicas: 2
  selector:
    matchLabels: {app.kubernetes.io/name: pto-server}
  strategy:
    type: RollingUpdate
    rollingUpdate: {maxUnavailable: 0, maxSurge: 1}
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
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: pto-server
          image: pto-server:dev
          imagePullPolicy: IfNotPresent
          # The image's entrypoint and defaults: --listen 0.0.0.0:50051 --data-dir /var/lib/pto
          # --metrics-address 0.0.0.0:9090 (as PTO_* variables). The data directory is cleared
          # here: the store is the database (--database-url and --data-dir exclude each other).
          env:
            - name: PTO_DATA_DIR
              value: ""
            - name: PTO_DATABASE_URL
              valueFrom:
                secretKeyRef: {name: pto-database, key: url}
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
          # grpc.health.v1.Health: SERVING once started (the database reached, its schema
          # current), NOT_SERVING from SIGTERM on, so a stopping replica leaves the Service
          # before its streams end. A replica that cannot reach the database at start exits,
          # and Kubernetes restarts it.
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
            - {name: tmp, mountPath: /tmp}
            - {name: data, mountPath: /var/lib/pto}   # the image's VOLUME; unused, kept empty
      volumes:
        - name: tmp
          emptyDir: {sizeLimit: 64Mi}
        - name: data
          emptyDir: {sizeLimit: 16Mi}
