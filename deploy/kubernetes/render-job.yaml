# Renders frames 1-240 of a scene in 16 shards as a Kubernetes Indexed Job: each pod draws the
# shard of its completion index (every 16th frame from it) into a shared volume, leaving out
# frames that exist (a retried pod resumes) and appending to its own manifest.
apiVersion: batch/v1
kind: Job
metadata:
  name: sdfc-render
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimit: 32
  # Exit codes 1 and 2 are the scene's or the command line's fault: retrying cannot help.
  podFailurePolicy:
    rules:
      - action: FailJob
        onExitCodes:
          containerName: sdfc
          operator: In
          values: [1, 2]
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sdfc
          image: sdfc:latest
          args:
            - render
            - /shot/shot.sdf
            - -o
            - /shot/frames/shot_%04d.png
            - --frames
            - "1-240"
            - --width
            - "1920"
            - --height
            - "1080"
            - --backend
            - cpu
            - --shard
            - $(JOB_COMPLETION_INDEX)/16
            - --skip-existing
            - --manifest
            - /shot/manifest-$(JOB_COMPLETION_INDEX).jsonl
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
          volumeMounts:
            - name: shot
              mountPath: /shot
      volumes:
        - name: shot
          persistentVolumeClaim:
            claimName: sdfc-shot
