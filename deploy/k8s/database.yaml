# PostgreSQL for pto-server's replicas (deploy/README.md, "Kubernetes"): one pod with a claim,
# reached as pto-postgres:5432. The replicas keep scenes, versions and jobs in it, so losing this
# claim loses them: back it up like any database (pg_dump), or use an external, managed
# PostgreSQL instead: then leave this file out and put its URL in database-secret.yaml.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: pto-postgres
  labels: {app.kubernetes.io/name: pto-postgres}
spec:
  serviceName: pto-postgres
  replicas: 1
  selector:
    matchLabels: {app.kubernetes.io/name: pto-postgres}
  template:
    metadata:
      labels: {app.kubernetes.io/name: pto-postgres}
    spec:
      terminationGracePeriodSeconds: 60   # a clean shutdown checkpoints; no recovery at start
      securityContext:
        runAsNonRoot: true
        runAsUser: 999        # the image's postgres user
        fsGroup: 999
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: postgres
          image: docker.io/library/postgres:15
          env:
            - name: POSTGRES_USER
              value: pto
            - name: POSTGRES_DB
              value: pto
            - name: POSTGRES_PASSWORD
              valueFrom:
                secretKeyRef: {name: pto-database, key: password}
            - name: PGDATA
              value: /var/lib/postgresql/data/pgdata
          ports:
            - {name: postgres, containerPort: 5432}
          resources:
            requests: {cpu: 250m, memory: 256Mi}
            limits: {cpu: "1", memory: 1Gi}
          readinessProbe:
            exec: {command: [pg_isready, -U, pto, -d, pto]}
            periodSeconds: 5
          livenessProbe:
            exec: {command: [pg_isready, -U, pto, -d, pto]}
            periodSeconds: 10
            failureThreshold: 6
          securityContext:
            allowPrivilegeEscalation: false
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: pto-postgres-data, mountPath: /var/lib/postgresql/data}
            - {name: run, mountPath: /var/run/postgresql}
      volumes:
        - name: run
          emptyDir: {}
  volumeClaimTemplates:
    - metadata:
        name: pto-postgres-data
        labels: {app.kubernetes.io/name: pto-postgres}
      spec:
        accessModes: [ReadWriteOnce]
        resources:
          requests: {storage: 5Gi}
---
apiVersion: v1
kind: Service
metadata:
  name: pto-postgres
  labels: {app.kubernetes.io/name: pto-postgres}
spec:
  selector: {app.kubernetes.io/name: pto-postgres}
  ports:
    - {name: postgres, port: 5432, targetPort: postgres}
