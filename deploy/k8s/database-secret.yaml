# The database the replicas share: its URL (read by pto-server as PTO_DATABASE_URL) and the
# password database.yaml's PostgreSQL is created with. CHANGE BOTH before applying, for example:
#   kubectl create secret generic pto-database \
#     --from-literal=password="$(openssl rand -hex 16)" \
#     --from-literal=url="postgresql://pto:<that password>@pto-postgres:5432/pto"
# and leave this file out. For an external PostgreSQL, only `url` is needed.
apiVersion: v1
kind: Secret
metadata:
  name: pto-database
  labels: {app.kubernetes.io/name: pto-server}
type: Opaque
stringData:
  password: change-me
  url: postgresql://pto:change-me@pto-postgres:5432/pto
