{{- if not .Values.broker.existingSecret }}
apiVersion: v1
kind: Secret
metadata:
  name: {{ include "msk.fullname" . }}
  labels:
    {{- include "msk.labels" . | nindent 4 }}
type: Opaque
stringData:
  brokerUrl: {{ .Values.broker.url | quote }}
  resultBackend: {{ .Values.broker.resultBackend | default .Values.broker.url | quote }}
  {{- if .Values.database.url }}
  databaseUrl: {{ .Values.database.url | quote }}
  {{- end }}
{{- end }}
