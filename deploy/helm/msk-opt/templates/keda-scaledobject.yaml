{{- if .Values.keda.enabled }}
# Scales the workers on the length of the simulation queue (the Redis list Celery uses).
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: {{ include "msk.fullname" . }}-worker
  labels:
    {{- include "msk.labels" . | nindent 4 }}
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    name: {{ include "msk.fullname" . }}-worker
  minReplicaCount: {{ .Values.keda.minReplicas }}
  maxReplicaCount: {{ .Values.keda.maxReplicas }}
  pollingInterval: {{ .Values.keda.pollingInterval }}
  cooldownPeriod: {{ .Values.keda.cooldownPeriod }}
  triggers:
    - type: redis
      metadata:
        address: {{ .Values.keda.redisAddress | quote }}
        databaseIndex: {{ .Values.keda.redisDatabase | quote }}
        {{- if .Values.broker.namespace }}
        listName: {{ printf "%s:%s" .Values.broker.namespace .Values.broker.queue | quote }}
        {{- else }}
        listName: {{ .Values.broker.queue | quote }}
        {{- end }}
        listLength: {{ .Values.keda.listLength | quote }}
      {{- if .Values.keda.authenticationRef }}
      authenticationRef:
        name: {{ .Values.keda.authenticationRef }}
      {{- end }}
{{- end }}
