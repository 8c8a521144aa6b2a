# More replicas when planning keeps the CPUs busy (a job holds one worker for its whole time
# budget). Scaling down stops a replica: its running jobs get --shutdown-grace (10 s) and are then
# cancelled, so it waits for a quiet spell longer than a typical job. The replicas share the
# database of database.yaml (deployment.yaml), so any number of them serve the same scenes and jobs.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: pto-server
  labels: {app.kubernetes.io/name: pto-server}
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: pto-server
  minReplicas: 2
  maxReplicas: 4
  metrics:
    - type: Resource
      resource:
        name: cpu
        target: {type: Utilization, averageUtilization: 70}
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 30
      policies: [{type: Pods, value: 1, periodSeconds: 60}]
    scaleDown:
      stabilizationWindowSeconds: 600
      policies: [{type: Pods, value: 1, periodSeconds: 300}]
